"""Form widgets shared by the panels: a combo box of ``(value, text)`` choices."""

from __future__ import annotations

from collections.abc import Iterable

from PySide6.QtWidgets import QComboBox


def choice_combo(
    choices: Iterable[tuple[object, str]], tip: str = "", current: object = None
) -> QComboBox:
    """A combo box showing each choice's text and holding its value as the item data.

    ``current`` selects the choice of that value (the first when none has it).
    """
    box = QComboBox()
    for value, text in choices:
        box.addItem(text, value)
    box.setCurrentIndex(max(box.findData(current), 0))
    if tip:
        box.setToolTip(tip)
    return box
