"""The fit page's commands as QActions, and its one question.

One QAction per command, shared by its button, its shortcut and any menu, so a label
that changes ("Lock neck") never drops the shortcut (issue 13). The shortcuts work
while the focus is anywhere on the page (``WidgetWithChildrenShortcut``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMessageBox, QToolButton, QWidget

FIT_ACTIONS = (
    ("fit", "Fit", "", "Fit the skeleton to this snapshot afresh"),
    (
        "fit_all",
        "Fit all",
        "",
        "Fit every snapshot without an up-to-date fit; hand-corrected fits are kept",
    ),
    (
        "fit_all_manual",
        "Refit hand-corrected too",
        "",
        "Fit every snapshot of the view, replacing hand-corrected fits too",
    ),
    ("lock", "Lock joint", "L", "Keep the selected joint's angle in a refit"),
    ("refit", "Refit unlocked", "R", "Refit the unlocked joints from this pose"),
    ("link", "Link views", "", "Find the shift that plays two views in step"),
)
"""(name, label, shortcut, tooltip) of each command."""


def make_actions(page: QWidget, slots: Mapping[str, Callable[[], object]]) -> dict[str, QAction]:
    """The page's QActions, added to ``page``, each triggering ``slots[name]``."""
    actions = {}
    for name, text, key, tip in FIT_ACTIONS:
        action = QAction(text, page)
        if key:
            action.setShortcut(QKeySequence(key))
            tip = f"{tip} ({key})"
        action.setToolTip(tip)
        action.setStatusTip(tip)
        action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        action.triggered.connect(lambda _=False, f=slots[name]: f())
        page.addAction(action)
        actions[name] = action
    actions["lock"].setCheckable(True)
    return actions


def tool_button(action: QAction) -> QToolButton:
    """A text button that shows and triggers ``action`` (its label, state and tooltip)."""
    button = QToolButton()
    button.setDefaultAction(action)
    button.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextOnly)
    return button


def ask_replace_hand_fit(parent: QWidget, snapshot_id: str | None) -> bool:
    """Ask whether to replace a hand-corrected fit by a fresh one."""
    answer = QMessageBox.question(
        parent,
        "Replace the hand-corrected fit?",
        f"The fit of {snapshot_id} was corrected by hand. Fit it afresh and drop the "
        "corrections? (Refit unlocked keeps the locked joints instead.)",
        QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.Cancel,
        QMessageBox.StandardButton.Cancel,
    )
    return answer == QMessageBox.StandardButton.Yes
