"""The cut engine slot: GrabCut by default, a SAM-family ONNX model end to end."""

from __future__ import annotations

import numpy as np
import pytest
from factories.sam_synth import bright_pair, write_models

from herdstudio.core.cut.engine import GrabCutEngine, SamEngine, load_engine, stroke_points
from herdstudio.core.cut.herd import Member, herd_cut
from herdstudio.core.cut.strokes import Stroke
from herdstudio.core.errors import InputFileError


def iou(a, b):
    return float((a & b).sum() / max(1, (a | b).sum()))


def test_the_default_engine_is_the_herd_cut():
    image, labels = bright_pair()
    engine = load_engine("grabcut")
    assert isinstance(engine, GrabCutEngine)
    rect = (20, 25, 100, 70)
    a = engine.cut(image, rect).full_mask()
    assert np.array_equal(a, herd_cut(image, rect).full_mask())


def test_sam_engine_box_and_points_in_mask_out_accepted_pixels_kept(tmp_path):
    image, labels = bright_pair()
    engine = load_engine("sam", write_models(tmp_path / "sam"))
    assert isinstance(engine, SamEngine)
    seen = []
    run = engine.model.decoder.run
    engine.model.decoder.run = lambda names, feeds: seen.append(feeds) or run(names, feeds)
    left = engine.cut(image, (20, 25, 105, 72))
    assert iou(left.full_mask(), labels == 1) > 0.9
    member = Member(left.mask, left.bbox)
    whole = (15, 20, 215, 85)  # both animals; the left one is accepted
    nose = Stroke(np.array([[200.5, 60.5], [205.5, 62.5]]), 4.0, "bg")
    right = engine.cut(image, whole, members=[member], strokes=[nose])
    mask = right.full_mask()
    assert not (mask & left.full_mask()).any()  # accepted animals stay background
    assert iou(mask, labels == 2) > 0.85 and not mask[60, 200]  # the stroke is obeyed
    feeds = seen[-1]
    assert feeds["point_labels"].tolist()[0][:2] == [2.0, 3.0]  # the box's corners
    assert set(feeds["point_labels"][0, 2:].tolist()) == {0.0}  # the stroke, as points
    assert feeds["orig_im_size"].tolist() == [
        right.state.crop[3] - right.state.crop[1],
        right.state.crop[2] - right.state.crop[0],
    ]
    refined = herd_cut(image, whole, members=[member], strokes=[nose], previous=right)
    assert refined.state.rect == right.state.rect  # a GrabCut refine continues from it


def test_strokes_become_labelled_points():
    fg = Stroke(np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0], [4.0, 4.0], [5.0, 5.0]]), 2, "fg")
    bg = Stroke(np.array([[9.0, 9.0]]), 2, "probable_bg")
    points, labels = stroke_points([fg, bg])
    assert len(points) == 5 and labels.tolist() == [1, 1, 1, 1, 0]


@pytest.mark.parametrize(
    ("name", "model", "words"),
    [
        ("sam", None, "needs --model"),
        ("sam", "missing-folder", "give the folder"),
        ("sam", "nowhere/sam_encoder.onnx", "no such file"),
        ("magic", None, "unknown engine"),
        ("grabcut", "x.onnx", "is for --engine sam"),
    ],
)
def test_bad_engine_or_model_is_one_line(tmp_path, name, model, words):
    with pytest.raises(InputFileError, match=words) as caught:
        load_engine(name, None if model is None else tmp_path / model)
    assert "\n" not in str(caught.value)


def test_a_file_that_is_not_a_model_is_one_line(tmp_path):
    folder = write_models(tmp_path / "sam")
    (folder / "tiny_decoder.onnx").write_bytes(b"not a model")
    with pytest.raises(InputFileError, match="not an ONNX model") as caught:
        load_engine("sam", folder)
    assert "\n" not in str(caught.value)
    swapped = write_models(tmp_path / "swapped")
    encoder, decoder = swapped / "tiny_encoder.onnx", swapped / "tiny_decoder.onnx"
    with pytest.raises(InputFileError, match="not a SAM"):
        load_engine("sam", f"{decoder},{encoder}")
