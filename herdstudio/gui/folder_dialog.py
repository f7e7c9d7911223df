"""The folder dialog of a first Save: pick an existing folder or type the name of a new one.

``QFileDialog.getExistingDirectory`` refuses a name that does not exist yet, but a project
is usually saved into a new folder (``herd.herd``). ``FolderDialog`` accepts a typed name
whose parent folder exists; the save then creates it.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import QFileDialog, QLineEdit, QWidget


class FolderDialog(QFileDialog):
    """A directory chooser that also takes a new folder's name; the answer is ``chosen``."""

    def __init__(self, parent: QWidget | None, title: str, start: str = "") -> None:
        super().__init__(parent, title, start)
        self.setFileMode(QFileDialog.FileMode.Directory)
        self.setOption(QFileDialog.Option.ShowDirsOnly, True)
        self.setOption(QFileDialog.Option.DontUseNativeDialog, True)  # accept() is ours
        self.setLabelText(QFileDialog.DialogLabel.FileName, "Folder")
        self.setLabelText(QFileDialog.DialogLabel.Accept, "Save")
        self.chosen: Path | None = None

    def typed_name(self) -> str:
        edit = self.findChild(QLineEdit, "fileNameEdit")
        return edit.text().strip() if edit is not None else ""

    def accept(self) -> None:
        """A typed name that does not exist yet, inside an existing folder, is the answer."""
        typed = self.typed_name()
        if typed:
            path = Path(typed).expanduser()
            path = path if path.is_absolute() else Path(self.directory().absolutePath()) / path
            if not path.exists() and path.parent.is_dir():
                self.chosen = path
                self.done(QFileDialog.DialogCode.Accepted)
                return
        super().accept()
        if self.result() == QFileDialog.DialogCode.Accepted and self.selectedFiles():
            self.chosen = Path(self.selectedFiles()[0])


def ask_folder(parent: QWidget | None, title: str, start: str = "") -> Path | None:
    """Ask for a folder to save into (existing or new); None if the user cancels."""
    dialog = FolderDialog(parent, title, start)
    return dialog.chosen if dialog.exec() == QFileDialog.DialogCode.Accepted else None
