"""The joint herd cut: alpha-expansion, cutting every box together, taking pixels back."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from factories.herd_pair import CALF_RECT, LEFT_RECT, two_touching

from herdstudio.core.cut import expansion
from herdstudio.core.cut.herd import Member, herd_cut
from herdstudio.core.cut.joint import joint_cut
from herdstudio.core.cut.together import cut_all, cut_one
from herdstudio.core.errors import MaskError


def full(piece: Member | None, shape: tuple[int, int]) -> np.ndarray:
    out = np.zeros(shape, bool)
    if piece is not None:
        x, y, w, h = piece.bbox
        out[y : y + h, x : x + w] = piece.mask
    return out


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def test_one_by_one_the_calf_is_lost_and_together_both_get_their_own_pixels():
    image, truth = two_touching()
    first = herd_cut(image, LEFT_RECT)
    assert iou(first.full_mask(), truth > 0) > 0.95  # the cow's cut took the calf too
    second = herd_cut(image, CALF_RECT, members=[Member(first.mask, first.bbox)])
    assert second.is_empty  # today: "GrabCut found no animal in the rectangle"
    together = cut_all(image, [LEFT_RECT, CALF_RECT])
    cow, calf = (full(p, truth.shape) for p in together.animals)
    assert iou(cow, truth == 1) > 0.9 and iou(calf, truth == 2) > 0.9
    assert not (cow & calf).any()


def test_accepted_second_the_calf_takes_its_pixels_back_from_an_unlocked_cut():
    image, truth = two_touching()
    first = herd_cut(image, LEFT_RECT)
    members = [Member(first.mask, first.bbox)]
    result, joint = cut_one(image, CALF_RECT, members=members, free=[0])
    assert joint is not None and not result.is_empty  # the cut as if the cow were not cut
    calf = full(joint.animals[0], truth.shape)
    cow = full(joint.retaken[0], truth.shape)
    assert iou(calf, truth == 2) > 0.9 and iou(cow, truth == 1) > 0.9
    assert joint.taken[0] == int((first.full_mask() & calf).sum()) > 0
    assert not (cow & ~first.full_mask()).any()  # an earlier cut only ever shrinks


def test_a_locked_cut_is_never_changed():
    image, truth = two_touching()
    first = herd_cut(image, LEFT_RECT)
    members = [Member(first.mask, first.bbox)]
    result, joint = cut_one(image, CALF_RECT, members=members, free=[])
    assert result.is_empty and joint is None
    together = joint_cut(image, [CALF_RECT], members=members)
    assert together.retaken == {} and together.taken == {}
    calf = full(together.animals[0], truth.shape)
    assert not (calf & first.full_mask()).any()


def test_animals_stay_in_their_boxes_and_progress_reaches_the_end():
    image, truth = two_touching(1)
    seen = []
    result = joint_cut(image, [LEFT_RECT, CALF_RECT], progress=lambda d, t: seen.append((d, t)))
    for piece, (x, y, w, h) in zip(result.animals, [LEFT_RECT, CALF_RECT], strict=True):
        px, py, pw, ph = piece.bbox
        assert px >= x and py >= y and px + pw <= x + w and py + ph <= y + h
    assert seen[-1][0] == seen[-1][1]
    with pytest.raises(MaskError, match="no rectangle"):
        joint_cut(image, [])


def test_a_foreground_stroke_fixes_its_pixels_to_its_animal():
    from herdstudio.core.cut.strokes import Stroke

    image, truth = two_touching()
    stroke = Stroke(np.array([[150.5, 80.5]]), 4.0, "fg")  # on the cow, inside both boxes
    result = joint_cut(image, [LEFT_RECT, CALF_RECT], strokes=[[], [stroke]])
    assert full(result.animals[1], truth.shape)[80, 150]


def test_each_expansion_move_is_the_best_of_its_kind():
    rng = np.random.default_rng(3)
    for _ in range(4):
        costs = (rng.random((3, 3, 3)) * 10).astype(np.float32)
        pairs = expansion.pair_weights(rng.integers(0, 255, (3, 3, 3)).astype(np.uint8), gamma=3)
        labels = rng.integers(0, 3, (3, 3))
        alpha = int(rng.integers(0, 3))
        best = min(
            expansion.energy(np.where(np.reshape(bits, (3, 3)), alpha, labels), costs, pairs)
            for bits in itertools.product([False, True], repeat=9)
        )
        moved = labels.copy()
        expansion.expand(moved, costs, alpha, pairs, (0, 3, 0, 3))
        assert expansion.energy(moved, costs, pairs) == pytest.approx(best, rel=1e-6)


def test_a_rectangle_inside_an_earlier_cut_gets_its_pixels_when_it_may_give_back():
    image, _ = two_touching()
    first = herd_cut(image, LEFT_RECT)
    members = [Member(first.mask, first.bbox)]
    inside = (160, 75, 30, 25)  # wholly inside the calf, which the cow's cut holds
    assert herd_cut(image, inside, members=members).is_empty
    _, joint = cut_one(image, inside, members=members, free=[0])
    assert joint is not None and joint.animals[0] is not None
