"""The session is the GUI's one undo gateway: project edits, values outside the project,
macros and merge ids all go through it."""

import re
from pathlib import Path

import numpy as np

import herdstudio.gui
from herdstudio.core.project.model import Project, Snapshot, View
from herdstudio.gui.session import DELETE, Session

GUI = Path(herdstudio.gui.__file__).parent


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
    merge_id = session.merge_id()
    for i in range(3):
        session.edit("Nudge", [("snapshots", "s0", _snap(i))], merge_id=merge_id)
    assert session.undo_stack.count() == 1
    session.undo_stack.undo()
    assert "s0" not in session.project.snapshots


class Shown:
    """A value kept outside the project, as the cut panel's draft model keeps its draft."""

    def __init__(self) -> None:
        self.value: object = None

    def show(self, value: object) -> None:
        self.value = value


def test_outside_edits_swap_a_value_and_merge_only_a_continued_step(qtbot):
    session, shown = Session(Project()), Shown()
    stack = session.undo_stack
    merge_id = session.merge_id()
    session.edit_outside("Stroke", shown.show, None, "pending", merge_id=merge_id)
    session.edit_outside("Proposal", shown.show, "pending", "proposal", merge_id=merge_id)
    assert shown.value == "proposal" and stack.count() == 1 and stack.undoText() == "Stroke"
    session.edit_outside("Other", shown.show, "elsewhere", "other", merge_id=merge_id)
    assert stack.count() == 2  # it does not start from "proposal": a step of its own
    session.edit_outside("Next", shown.show, "other", "next", merge_id=session.merge_id())
    assert stack.count() == 3  # another merge id
    for _ in range(3):
        stack.undo()
    assert shown.value is None
    stack.redo()
    assert shown.value == "proposal"


def test_a_macro_groups_project_and_outside_edits_into_one_step(qtbot):
    session, shown = Session(Project()), Shown()
    shown.value = "draft"
    with session.macro("Accept cut"):
        session.edit("Add s0", [("snapshots", "s0", _snap(0))])
        session.edit_outside("Clear draft", shown.show, "draft", None)
    assert session.undo_stack.count() == 1 and session.undo_stack.undoText() == "Accept cut"
    session.undo_stack.undo()
    assert shown.value == "draft" and not session.project.snapshots
    session.undo_stack.redo()
    assert shown.value is None and "s0" in session.project.snapshots


def test_merge_ids_are_never_the_same_twice(qtbot):
    session = Session(Project())
    ids = [session.merge_id() for _ in range(50)]
    assert len(set(ids)) == 50 and min(ids) >= 0


UNDO_MAKING = re.compile(
    r"QUndoCommand|beginMacro|endMacro|undo_stack\.push|def mergeWith|def id\("
    r"|merge_id\s*=\s*\d",
    re.IGNORECASE,
)


def test_only_the_session_makes_undo_commands():
    """No module but ``session.py`` makes, pushes or groups undo commands, and no merge id
    is a number written in the code (``Session.merge_id()`` hands them out)."""
    found = []
    for path in sorted(GUI.rglob("*.py")):
        if path.name == "session.py":
            continue
        for number, text in enumerate(path.read_text().splitlines(), 1):
            if UNDO_MAKING.search(text):
                found.append(f"{path.relative_to(GUI)}:{number}: {text.strip()}")
    assert not found, "undo outside the Session gateway:\n" + "\n".join(found)
