"""Form widgets shared by the panels: a combo box of ``(value, text)`` choices."""

from __future__ import annotations

from collections.abc import Iterable

from PySide6.QtWidgets import QComboBox


def choice_combo(choices: Iterable[tuple[object, str]], tip: str) -> QComboBox:
    """A combo box showing each choice's text and holding its value as the item data."""
    box = QComboBox()
    for value, text in choices:
        box.addItem(text, value)
    box.setToolTip(tip)
    return box
