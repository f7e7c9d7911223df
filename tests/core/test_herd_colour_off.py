"""Herd-aware cutting with the herd's colours off: a box where nothing is found does not
crash (``_Setup.spill_sides`` has no colour model to judge a neighbour by, and says so)."""

from __future__ import annotations

import numpy as np
import pytest
from factories.herd_synth import GRASS, herd_photo

from herdstudio.core.cut import herd


@pytest.fixture(scope="module")
def accepted():
    """A synthetic herd photo and its first two animals, cut and accepted."""
    image, animals = herd_photo(np.random.default_rng(0), count=3)
    members: list[herd.Member] = []
    for rect, _ in animals[:2]:
        result = herd.herd_cut(image, rect, members=members)
        members.append(herd.Member(result.mask, result.bbox))
    return image, members


def _inside(member: herd.Member) -> tuple[int, int, int, int]:
    """A small box in the middle of an accepted animal (all sure background)."""
    x, y, _, _ = member.bbox
    ys, xs = np.nonzero(member.mask)
    cx, cy = x + int(xs.mean()), y + int(ys.mean())
    return (cx - 12, cy - 8, 24, 16)


def _spy_spill_sides(monkeypatch) -> list[tuple[int, int, list[str]]]:
    """Record (colour rows, foreground samples, sides) of every ``spill_sides`` call."""
    calls = []
    original = herd._Setup.spill_sides

    def spy(self, labels):
        sides = original(self, labels)
        calls.append((self.extra, int(np.count_nonzero(labels & 1)), sides))
        return sides

    monkeypatch.setattr(herd._Setup, "spill_sides", spy)
    return calls


@pytest.mark.parametrize("shape", [True, False], ids=["shape prior on", "shape prior off"])
@pytest.mark.parametrize("where", ["inside an accepted animal", "a photo of plain grass"])
def test_color_off_with_members_on_a_box_with_nothing_in_it(accepted, monkeypatch, shape, where):
    image, members = accepted
    rect = _inside(members[0])
    if where == "a photo of plain grass":
        image = np.empty_like(image)
        image[:] = GRASS
        rect = (100, 40, 80, 60)
    calls = _spy_spill_sides(monkeypatch)
    options = herd.HerdOptions(color=False, shape=shape)
    result = herd.herd_cut(image, rect, members=members, options=options)
    extra, samples, sides = calls[0]
    assert extra == 0 and samples < 10 and sides == []  # the early return was taken
    assert result.mask.dtype == bool and result.mask.shape == result.bbox[:1:-1]
    taken = np.zeros(image.shape[:2], bool)
    for member in members:
        x, y, w, h = member.bbox
        taken[y : y + h, x : x + w] |= member.mask
    assert not (result.full_mask() & taken).any()  # accepted pixels stay out
