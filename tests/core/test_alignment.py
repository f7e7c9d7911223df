"""Alignment by the body: the silhouette's trunk, the fitted trunk where fits agree, and
frames whose alignment is doubtful."""

from __future__ import annotations

import numpy as np
from factories.export_synth import draw_animal

from herdstudio.core.animate.alignment import body_anchors, silhouette_trunk


def test_the_trunk_ignores_the_legs():
    a, _ = draw_animal(0.0, 30)
    b, _ = draw_animal(0.25, 30)  # legs swung: the bbox and the centroid move, the body not
    ta, tb = silhouette_trunk(a), silhouette_trunk(b)
    assert abs(ta.centre[0] - tb.centre[0]) < 1.0 and abs(ta.centre[1] - tb.centre[1]) < 1.0
    assert 0.5 < ta.share <= 1.0 and ta.length > 40


def test_consistent_fits_anchor_and_a_far_fit_is_doubtful():
    masks = [draw_animal(k / 6, 30)[0] for k in range(6)]
    trunks = [silhouette_trunk(m) for m in masks]
    roots = [(t.centre[0] + 5.0, t.centre[1] - 2.0) for t in trunks]
    roots[4] = (trunks[4].centre[0] + 40.0, trunks[4].centre[1])  # a fit gone astray
    anchors = body_anchors(masks, roots, [0.8] * 6)
    assert [a.source for a in anchors] == ["fit"] * 4 + ["silhouette", "fit"]
    assert anchors[4].doubtful.startswith("the fit and the silhouette's trunk disagree")
    # the fallback lands where a consistent fit would: trunk centre plus the herd's offset
    assert np.allclose(anchors[4].anchor, (trunks[4].centre[0] + 5.0, trunks[4].centre[1] - 2.0))
    assert all(not a.doubtful for i, a in enumerate(anchors) if i != 4)


def test_without_fits_every_frame_is_on_its_trunk():
    masks = [draw_animal(k / 4, 20 + 4 * k)[0] for k in range(4)]  # a calf among adults
    anchors = body_anchors(masks, [None] * 4, [0.0] * 4)
    for mask, anchor in zip(masks, anchors, strict=True):
        assert anchor.source == "silhouette" and not anchor.doubtful
        assert np.allclose(anchor.anchor, silhouette_trunk(mask).centre)
