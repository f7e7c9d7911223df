"""The template editor's undo step: swap one immutable ``Template`` for another."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtGui import QUndoCommand

from herdstudio.core.pose.skeleton import Template

if TYPE_CHECKING:
    from herdstudio.gui.panels.template_editor import TemplateEditor


class TemplateEdit(QUndoCommand):
    """One template edit on the session's undo stack: swap the editor's template.

    An *open* (``opened`` given: the file paths before and after) also swaps the file,
    the source combo, the framing and the status, so undoing it shows the old template
    as it was shown.
    """

    def __init__(
        self,
        editor: TemplateEditor,
        text: str,
        before: Template,
        after: Template,
        opened: tuple[Path | None, Path | None] | None = None,
    ) -> None:
        super().__init__(text)
        self._editor, self._before, self._after = editor, before, after
        self._opened = opened

    def redo(self) -> None:
        self._show(self._after, 1, f"Loaded {self._after.source or self._after.name}")

    def undo(self) -> None:
        self._show(self._before, 0, f"Undone: {self.text()}; back to {self._before.name}.")

    def _show(self, template: Template, side: int, status: str) -> None:
        editor = self._editor
        editor.set_template(template, keep_path=True)
        if self._opened is not None:
            editor.path = self._opened[side]
            editor.show_source(template)
            editor.frame_all()
            editor.status.setText(status)
