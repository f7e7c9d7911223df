"""core.project.edit: the undoable swaps behind the GUI's undo stack, without Qt."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from herdstudio.core.project.edit import DELETE, Edit, swap
from herdstudio.core.project.model import (
    RESULT_FIELDS,
    TABLE_FIELDS,
    VALUE_FIELDS,
    Parameters,
    Project,
    Snapshot,
    View,
)


def _snap(i: int, view: str = "v1") -> Snapshot:
    return Snapshot(id=f"s{i}", view=view, mask=np.ones((4, 5), bool), bbox=(i, 0, 5, 4))


@pytest.fixture
def project() -> Project:
    project = Project(views={"v1": View(id="v1", image="images/a.png")})
    for i in range(3):
        project.snapshots[f"s{i}"] = _snap(i)
    return project


def test_the_field_lists_come_from_the_project_dataclass():
    names = {f.name for f in dataclasses.fields(Project)}
    assert set(TABLE_FIELDS) | set(VALUE_FIELDS) == names - {"folder"}
    assert set(RESULT_FIELDS) == {"distances", "cycles", "fits", "headings", "link"}


def test_apply_revert_restores_values_and_positions(project):
    moved = dataclasses.replace(project.snapshots["s2"], flipped=True)
    edit = Edit("Delete s1, flip s2", [("snapshots", "s1", DELETE), ("snapshots", "s2", moved)])
    seen = []
    edit.apply(project, lambda field, key: seen.append((field, key)))
    assert list(project.snapshots) == ["s0", "s2"] and project.snapshots["s2"].flipped
    edit.revert(project, lambda field, key: seen.append((field, key)))
    assert list(project.snapshots) == ["s0", "s1", "s2"] and not project.snapshots["s2"].flipped
    assert seen == [
        ("snapshots", "s1"),
        ("snapshots", "s2"),
        ("snapshots", "s2"),
        ("snapshots", "s1"),
    ]
    edit.apply(project)  # redo after undo
    assert "s1" not in project.snapshots


def test_value_fields_swap_whole_values(project):
    edit = Edit("Points", [("parameters", "", Parameters(points=60)), ("link", "", DELETE)])
    seen = []
    edit.apply(project, lambda field, key: seen.append((field, key)))
    assert project.parameters.points == 60 and project.link is None
    edit.revert(project)
    assert project.parameters == Parameters()
    assert seen == [("parameters", ""), ("link", "")]


def test_merge_keeps_the_first_old_values_and_the_last_new_ones(project):
    first = Edit("Nudge", [("snapshots", "s0", _snap(10))], merge_id=7)
    first.apply(project)
    for i in (11, 12):
        later = Edit("Nudge", [("snapshots", "s0", _snap(i))], merge_id=7)
        later.apply(project)
        assert first.merge(later)
    assert project.snapshots["s0"].bbox[0] == 12
    first.revert(project)
    assert project.snapshots["s0"].bbox[0] == 0
    first.apply(project)
    assert project.snapshots["s0"].bbox[0] == 12


@pytest.mark.parametrize(
    "other",
    [
        Edit("Nudge", [("snapshots", "s1", None)], merge_id=7),  # another key
        Edit("Nudge", [("snapshots", "s0", None)], merge_id=8),  # another id
        Edit("Nudge", [("snapshots", "s0", None)]),  # not mergeable
    ],
)
def test_edits_on_other_keys_or_ids_do_not_merge(other):
    assert not Edit("Nudge", [("snapshots", "s0", None)], merge_id=7).merge(other)
    assert not Edit("Nudge", [("snapshots", "s0", None)]).merge(other)


def test_swap_inserts_at_an_index_and_refuses_unknown_fields(project):
    old, index = swap(project, "snapshots", "s1", DELETE)
    assert index == 1 and old.id == "s1"
    swap(project, "snapshots", "s1", old, index)
    assert list(project.snapshots) == ["s0", "s1", "s2"]
    with pytest.raises(KeyError, match="unknown project field 'folder'"):
        swap(project, "folder", "", None)


def test_detached_copies_tables_not_values(project):
    copy = project.detached()
    Edit("Delete", [("snapshots", "s0", DELETE)]).apply(project)
    assert "s0" in copy.snapshots and copy.snapshots["s1"] is project.snapshots["s1"]
    assert all(getattr(copy, f) is not getattr(project, f) for f in TABLE_FIELDS)
