"""``Snapshot.by_hand``: a cut corrected by hand is saved as such (locked), files saved
before the field load unlocked, a wrong value names the field, and the CLI's herd and the
joint cut treat it as locked."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from factories.herd_synth import CALF_RECT, LEFT_RECT, two_touching
from factories.project_samples import sample_project, write_photos

from herdstudio.commands.cut import herd_of
from herdstudio.core.cut.accept import is_unlocked
from herdstudio.core.cut.herd import Member, herd_cut
from herdstudio.core.cut.together import cut_one
from herdstudio.core.errors import ProjectError
from herdstudio.core.project.disk.io import load_project, save_project


@pytest.fixture
def saved(tmp_path):
    project = sample_project(write_photos(tmp_path / "photos"))
    first = next(iter(project.snapshots))
    project.snapshots[first] = replace(project.snapshots[first], by_hand=True)
    save_project(project, tmp_path / "p.herd")
    return project, first


def test_by_hand_is_saved_only_when_set_and_loads_back(saved):
    project, first = saved
    document = json.loads((project.folder / "project.json").read_text())
    marks = {s["id"]: s.get("by_hand") for s in document["snapshots"]}
    assert marks[first] is True and all(v is None for k, v in marks.items() if k != first)
    loaded = load_project(project.folder)
    assert [s.by_hand for s in loaded.snapshots.values()] == [
        s.by_hand for s in project.snapshots.values()
    ]


def test_a_file_saved_before_by_hand_loads_unlocked_and_a_wrong_value_is_named(saved):
    project, first = saved
    path = project.folder / "project.json"
    document = json.loads(path.read_text())
    for entry in document["snapshots"]:  # as an older herdstudio wrote it
        entry.pop("by_hand", None)
    path.write_text(json.dumps(document))
    assert not any(s.by_hand for s in load_project(project.folder).snapshots.values())
    document["snapshots"][0]["by_hand"] = "yes"
    path.write_text(json.dumps(document))
    with pytest.raises(ProjectError, match=r"snapshots\[0\]\.by_hand"):
        load_project(project.folder)


def test_a_cut_corrected_by_hand_is_locked_for_the_cli_and_the_joint_cut(saved):
    project, first = saved
    snapshot = project.snapshots[first]
    assert not is_unlocked(snapshot)
    assert is_unlocked(replace(snapshot, by_hand=False)) == (snapshot.cut_rect is not None)
    snapshots = [s for s in project.snapshots_of(snapshot.view) if s.mask.any()]
    _, free = herd_of(project, snapshot.view)
    assert snapshots.index(snapshot) not in free

    image, _ = two_touching()  # the cow took the calf; locked, it gives nothing back
    cow = herd_cut(image, LEFT_RECT)
    _, joint = cut_one(image, CALF_RECT, members=[Member(cow.mask, cow.bbox)], free=[])
    assert joint is None
    _, joint = cut_one(image, CALF_RECT, members=[Member(cow.mask, cow.bbox)], free=[0])
    assert joint is not None and 0 in joint.taken
