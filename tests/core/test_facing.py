"""Facing with an honest confidence: real herds facing left are called left, a half/half herd
is unsure, frontal silhouettes cannot be told, the user's facing is kept, Stop works."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest

from herdstudio.core.errors import Cancelled
from herdstudio.core.pipeline import ensure
from herdstudio.core.pose import facing_vote, heading
from herdstudio.core.pose.facing_text import facing_report, head_point, is_uncertain
from herdstudio.core.project.disk.io import load_project, save_project
from herdstudio.core.project.model import Project, Snapshot, View

WEIZMANN = (1, 2, 3, 4, 5, 6)  # Weizmann horses, all photographed facing left


def weizmann(shared_data, numbers=WEIZMANN) -> list[np.ndarray]:
    """Real horse silhouettes facing left, at half size (80-150 px wide)."""
    masks = []
    for n in numbers:
        path = shared_data / "weizmann-horse" / "figure_ground" / f"horse{n:03d}.jpg"
        mask = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE) > 128
        half = (mask.shape[1] // 2, mask.shape[0] // 2)
        masks.append(cv2.resize(mask.astype(np.uint8), half, interpolation=cv2.INTER_NEAREST) > 0)
    return masks


def herd_project(masks: list[np.ndarray], template: str = "horse") -> Project:
    project = Project()
    project.views["side"] = View("side", "missing.png", "side", template)
    for k, mask in enumerate(masks):
        ys, xs = np.nonzero(mask)
        crop = mask[ys.min() : ys.max() + 1, xs.min() : xs.max() + 1]
        sid = f"a{k + 1:02d}"
        bbox = (k * 200, 0, crop.shape[1], crop.shape[0])
        project.snapshots[sid] = Snapshot(sid, "side", crop, bbox)
    return project


@pytest.mark.slow
def test_a_herd_facing_left_is_called_left_and_mirrored_right(shared_data):
    masks = weizmann(shared_data)
    left = heading.compute_heading(herd_project(masks), "side")
    assert left.facing == "left" and left.herd_confidence > 0.6
    assert all(f in ("left", heading.UNKNOWN) for f in left.snapshots.values())
    right = heading.compute_heading(herd_project([m[:, ::-1] for m in masks]), "side")
    assert right.facing == "right" and right.herd_confidence > 0.6
    assert all(f in ("right", heading.UNKNOWN) for f in right.snapshots.values())


@pytest.mark.slow
def test_a_half_and_half_herd_has_low_confidence(shared_data):
    masks = weizmann(shared_data)
    half = [m if k % 2 else m[:, ::-1] for k, m in enumerate(masks)]
    estimate = heading.compute_heading(herd_project(half), "side")
    assert estimate.herd_confidence < 0.3
    truth = ["right" if k % 2 == 0 else "left" for k in range(len(half))]
    wrong = [
        sid
        for sid, t in zip(estimate.snapshots, truth, strict=True)
        if estimate.snapshots[sid] not in (t, heading.UNKNOWN)
    ]
    assert all(estimate.confidence[sid] < 0.9 for sid in wrong)


@pytest.mark.slow
def test_coco_597_elephants_all_face_right(shared_data):
    """COCO 597 (read only: its licence allows no derivatives): seven elephants walking right."""
    from test_motion_path_projects import coco_masks

    estimate = heading.compute_heading(
        herd_project(coco_masks(shared_data, 597, 22), "elephant"), "side"
    )
    assert estimate.facing == "right"
    assert set(estimate.snapshots.values()) == {"right"}


def saved(project: Project, folder) -> Project:
    """``project`` saved in ``folder`` with a gray photo big enough for its boxes."""
    from PIL import Image

    width = max(s.bbox[0] + s.bbox[2] for s in project.snapshots.values())
    photo = folder / "photo.png"
    Image.fromarray(np.full((120, width, 3), 128, np.uint8)).save(photo)
    project.views["side"] = dataclasses.replace(project.views["side"], image=str(photo))
    return load_project(save_project(project, folder / "p.herd"))


def frontal(width: int = 40, height: int = 70) -> np.ndarray:
    """A tall, mirror-symmetric silhouette: an animal seen from the front."""
    mask = np.zeros((height, width), bool)
    cv2.ellipse(
        mask.view(np.uint8),
        (width // 2, height // 2 + 8),
        (width // 2 - 2, height // 2 - 12),
        0,
        0,
        360,
        1,
        -1,
    )
    cv2.circle(mask.view(np.uint8), (width // 2, 10), 8, 1, -1)
    return mask


def test_a_frontal_silhouette_cannot_be_told_and_is_not_flipped():
    from test_heading import mirrored_herd

    project, _ = mirrored_herd(4)
    project.snapshots["front"] = Snapshot("front", "side", frontal(), (900, 0, 40, 70))
    estimate = heading.compute_heading(project, "side")
    assert estimate.snapshots["front"] == heading.UNKNOWN
    assert estimate.confidence["front"] == 0.0
    heading.apply_heading(project, estimate)
    assert not project.snapshots["front"].flipped  # it follows the herd's facing
    assert is_uncertain(project, "front")
    report = facing_report(project, "side")
    assert report["snapshots"]["front"]["side"] == "cannot tell"
    assert report["herd"] == estimate.facing


def test_the_users_facing_is_kept_and_saved(tmp_path):
    from test_heading import mirrored_herd

    project, truth = mirrored_herd(4)
    heading.apply_heading(project, heading.compute_heading(project, "side"))
    herd = project.headings["side"].facing
    sid = next(s for s, f in truth.items() if f == herd)
    other = "left" if herd == "right" else "right"
    changed, snapshot = heading.set_facing(project, sid, other)
    assert snapshot.flipped and changed.confidence[sid] == 1.0 and changed.manual == (sid,)
    project.headings["side"], project.snapshots[sid] = changed, snapshot
    again = heading.compute_heading(project, "side")
    assert again.snapshots[sid] == other and again.manual == (sid,)
    assert heading.apply_heading(project, again, changed) == []
    assert project.snapshots[sid].flipped
    x, _ = head_point(project, sid)  # the skeleton now faces the other way in the photo
    assert (x < project.snapshots[sid].mask.shape[1] / 2) == (other == "left")
    loaded = saved(project, tmp_path)
    assert loaded.headings["side"].manual == (sid,)
    assert loaded.headings["side"].herd_confidence == again.herd_confidence


def test_an_old_heading_without_the_new_fields_loads(tmp_path):
    from test_heading import mirrored_herd

    project, _ = mirrored_herd(3)
    heading.apply_heading(project, heading.compute_heading(project, "side"))
    import json

    folder = saved(project, tmp_path).folder
    document = json.loads((folder / "project.json").read_text())
    for key in ("herd_confidence", "manual"):
        del document["results"]["headings"]["side"][key]
    (folder / "project.json").write_text(json.dumps(document))
    loaded = load_project(folder)
    assert loaded.headings["side"].herd_confidence is None
    assert loaded.headings["side"].manual == ()


def test_stop_in_the_heading_step_changes_nothing():
    """The heading step checks its stop flag in the pairwise part and between snapshots."""
    from test_heading import mirrored_herd

    project, _ = mirrored_herd(40)
    flags = {sid: s.flipped for sid, s in project.snapshots.items()}
    calls = []

    def stop_soon(done: int, total: int) -> None:
        calls.append(done)
        if len(calls) == 50:  # past the 40 rows of the pairwise part, into the cues
            raise Cancelled("stopped")

    with pytest.raises(Cancelled):
        ensure(project, ("heading",), progress=stop_soon)
    assert not project.headings
    assert {sid: s.flipped for sid, s in project.snapshots.items()} == flags
    assert len(calls) == 50


def test_split_or_small_evidence_has_a_low_confidence():
    split = heading.Estimate(1, 0.0, fit_vote=-0.08, silhouette_vote=0.5, body_lead=0.2)
    clear = heading.Estimate(1, 0.0, fit_vote=0.1, silhouette_vote=0.5, body_lead=0.2)
    small = dataclasses.replace(clear, length=30)
    found = heading.combine([split, clear, small], np.zeros((3, 3)))
    assert found.facings == ["right", "right", "right"]
    assert found.confidence[0] <= facing_vote.SPLIT_CAP and found.confidence[1] > 0.9
    assert found.confidence[2] <= facing_vote.SMALL_CAP
    assert dataclasses.replace(clear, symmetry=0.9, aspect=0.5).frontal
    alone = heading.combine(
        [dataclasses.replace(clear, symmetry=0.9, aspect=0.5)], np.zeros((1, 1))
    )
    assert alone.facings == [heading.UNKNOWN] and alone.herd_confidence == 0.0


def test_info_and_order_json_report_the_facing(tmp_path, capsys):
    import json

    from test_heading import mirrored_herd

    from herdstudio.cli import main

    project, _ = mirrored_herd(4)
    project.snapshots["front"] = Snapshot("front", "side", frontal(), (520, 0, 40, 70))
    heading.apply_heading(project, heading.compute_heading(project, "side"))
    folder = saved(project, tmp_path).folder
    assert main(["info", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "facing: the herd faces" in out and "front (cannot tell, 0.00)" in out
    assert main(["order", str(folder), "--json"]) == 0
    facing = json.loads(capsys.readouterr().out)["facing"]
    assert facing["snapshots"]["front"] == {
        "side": "cannot tell",
        "confidence": 0.0,
        "by_hand": False,
    }
    assert set(facing["snapshots"]) == set(project.snapshots) and 0 <= facing["confidence"] <= 1


def test_a_herd_whose_cues_contradict_its_pairs_has_no_high_confidence():
    """One mirror group (the pairs say one facing) whose own cues split, as DAVIS's bear
    does against the quadruped template: no snapshot keeps a high confidence."""
    right = heading.Estimate(1, 0.1, fit_vote=0.1, silhouette_vote=0.6, body_lead=0.2)
    left = heading.Estimate(1, 0.1, fit_vote=-0.1, silhouette_vote=-0.6, body_lead=-0.2)
    mixed = heading.combine([right, right, right, left, left], np.zeros((5, 5)))
    cap = facing_vote.consistency(np.array([e.own for e in (right,) * 3 + (left,) * 2]), np.ones(5))
    assert cap == pytest.approx(0.2)
    assert max(mixed.confidence) <= cap
    agreeing = heading.combine([right, right, right], np.zeros((3, 3)))
    assert min(agreeing.confidence) > 0.9
