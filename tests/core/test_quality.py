"""A cycle that says how good it is: smooth, uneven, jerky or too few frames, with the
numbers behind the verdict, shown in the export's notes and in the player page."""

from __future__ import annotations

import numpy as np
from factories.export_synth import synthetic_project

from herdstudio.core.order.quality import cycle_quality, quality_notes
from herdstudio.core.project.model import Distances


def ring(n: int) -> Distances:
    """Distances of n poses evenly round a loop (chord lengths): neighbours are nearest."""
    angles = 2 * np.pi * np.arange(n) / n
    points = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    matrix = np.linalg.norm(points[:, None] - points[None], axis=2)
    return Distances(tuple(f"s{i}" for i in range(n)), matrix, "")


def test_a_cycle_in_loop_order_is_smooth_and_a_shuffled_one_jerky_or_unclear():
    distances = ring(12)
    smooth = cycle_quality([f"s{i}" for i in range(12)], distances)
    assert smooth.verdict == "smooth"
    assert smooth.frames == smooth.played_frames == 12
    assert smooth.mean_step < 0.5 and smooth.worst_step < 0.5
    shuffled = [f"s{i}" for i in (0, 6, 1, 7, 2, 8, 3, 9, 4, 10, 5, 11)]
    jerky = cycle_quality(shuffled, distances)
    assert jerky.verdict == "jerky" and jerky.worst_step > 1.25
    assert "jerky: 12 frames" in jerky.text
    noisy = Distances(distances.snapshot_ids, np.ones((12, 12)) - np.eye(12), "")
    assert cycle_quality([f"s{i}" for i in range(12)], noisy).verdict == "no clear motion"


def test_few_frames_are_too_few_for_a_loop_and_a_half_cycle_plays_back_and_forth():
    distances = ring(12)
    assert cycle_quality(["s0", "s1", "s2"], distances).verdict == "too few frames for a loop"
    few = cycle_quality(["s0", "s1", "s2"], distances, kind="half")
    assert few.verdict == "too few frames for a loop" and few.played_frames == 4
    half = cycle_quality(["s0", "s1", "s2", "s3"], distances, kind="half")
    assert half.played_frames == 6 and half.verdict == "smooth"


def test_a_cycle_the_distances_do_not_hold_has_no_verdict():
    assert cycle_quality(["s0", "x"], ring(5)) is None


def test_the_export_notes_and_the_player_say_the_verdict(tmp_path):
    from herdstudio.core.export.folder import export_project
    from herdstudio.core.order.ordering import compute_distances

    project = synthetic_project(tmp_path / "photos", views=(("side", 6, "full"),), link=False)
    project.distances["side"] = compute_distances(project, "side")
    notes = quality_notes(project, ["side"])
    assert len(notes) == 1 and notes[0].startswith("cycle of view 'side': ")
    result = export_project(project, tmp_path / "out", formats=("player",))
    assert notes[0] in result.notes
    page = (tmp_path / "out" / "player.html").read_text()
    verdict = notes[0].split(": ")[1]
    assert f'<p class="note">cycle of view &#x27;side&#x27;: {verdict}' in page


def test_order_json_of_a_matrix_carries_the_quality(tmp_path, capsys):
    import json

    from herdstudio.cli import main

    np.save(tmp_path / "d.npy", ring(10).matrix)
    assert main(["order", "--distances", str(tmp_path / "d.npy"), "--json"]) == 0
    quality = json.loads(capsys.readouterr().out)["quality"]
    assert quality["verdict"] == "smooth" and quality["frames"] >= 4
