import numpy as np

from herdstudio.core.project.model import Project, Snapshot, View
from herdstudio.gui.session import DELETE, Session


def _snap(i: int) -> Snapshot:
    return Snapshot(id=f"s{i}", view="v1", mask=np.ones((4, 5), bool), bbox=(0, 0, 5, 4))


def test_edit_undo_redo_restores_order(qtbot):
    project = Project(views={"v1": View(id="v1", image="images/a.png")})
    for i in range(3):
        project.snapshots[f"s{i}"] = _snap(i)
    session = Session(project)
    seen = []
    session.changed.connect(lambda f, k: seen.append((f, k)))
    session.edit("Delete s1", [("snapshots", "s1", DELETE)])
    assert list(project.snapshots) == ["s0", "s2"]
    session.undo_stack.undo()
    assert list(project.snapshots) == ["s0", "s1", "s2"]
    session.undo_stack.redo()
    assert "s1" not in project.snapshots
    assert ("snapshots", "s1") in seen


def test_merge_id_merges_nudges(qtbot):
    session = Session(Project())
    for i in range(3):
        session.edit("Nudge", [("snapshots", "s0", _snap(i))], merge_id=7)
    assert session.undo_stack.count() == 1
    session.undo_stack.undo()
    assert "s0" not in session.project.snapshots
