"""The view chooser shared by the panels: one combo item per project view."""

from __future__ import annotations

from PySide6.QtWidgets import QComboBox

from herdstudio.core.project.model import Project


def refill_view_box(box: QComboBox, project: Project) -> None:
    """List the project's views in ``box``, keeping the current one where it still exists.

    Signals are blocked while refilling, so the caller decides what to refresh afterwards.
    """
    current = box.currentData()
    box.blockSignals(True)
    box.clear()
    for view in project.views.values():
        box.addItem(view.id, view.id)
    box.setCurrentIndex(max(box.findData(current), 0))
    box.blockSignals(False)
