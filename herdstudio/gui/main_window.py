"""The main window: composes the four panels, menus, toolbar and status bar.

It holds no logic of its own beyond wiring: file flows live in ``Document``, each panel
in its module, questions to the user in the ``show_error``/``ask_*`` methods (one each,
so tests can answer them).
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QSettings, QTimer
from PySide6.QtGui import QAction, QCloseEvent, QKeySequence
from PySide6.QtWidgets import (
    QFileDialog,
    QMainWindow,
    QMessageBox,
    QTabWidget,
    QWidget,
)

from herdstudio.core.project.model import ViewAxis
from herdstudio.gui import warning_relay
from herdstudio.gui.cut.panel import CutPanel
from herdstudio.gui.dialogs import HelpDialog, ViewsDialog
from herdstudio.gui.document import Document
from herdstudio.gui.edits import set_views
from herdstudio.gui.export_dialog import ExportDialog
from herdstudio.gui.facing_review import FacingReview
from herdstudio.gui.folder_dialog import ask_folder
from herdstudio.gui.job_status import JobStatus
from herdstudio.gui.panels import thumbnails
from herdstudio.gui.panels.graph_panel import GraphPanel
from herdstudio.gui.panels.playback_panel import PlaybackPanel
from herdstudio.gui.panels.skeleton_panel import SkeletonPanel
from herdstudio.gui.recovery import RecoveryEntry, RecoveryStore
from herdstudio.gui.session import Session
from herdstudio.gui.settings import make_settings, recent_projects, recovery_root
from herdstudio.gui.workers import JobRunner

AUTOSAVE_MS = 30_000
SHOWN_BY_THEIR_PANEL = ("export", "order ", "save", "autosave", "open project")
"""Jobs whose failure their own dialog or panel (or the document) shows: no second dialog."""
PANELS = (
    ("cut", "Cut", CutPanel),
    ("graph", "Graph", GraphPanel),
    ("skeleton", "Skeleton", SkeletonPanel),
    ("playback", "Playback", PlaybackPanel),
)


class MainWindow(QMainWindow):
    """herdstudio's window: cut, graph, skeleton and playback panels as tabs."""

    def __init__(
        self,
        session: Session | None = None,
        runner: JobRunner | None = None,
        *,
        settings: QSettings | None = None,
        recovery: RecoveryStore | None = None,
    ) -> None:
        super().__init__()
        self.session = session or Session(parent=self)
        self.runner = runner or JobRunner(self)
        self.settings = settings or make_settings()
        self.document = Document(
            self.session, self.settings, recovery or RecoveryStore(recovery_root()), self, self
        )
        self.session.project_replaced.connect(self._read_thumbnail_photos)  # before the panels
        self._read_thumbnail_photos()
        self.tabs = QTabWidget()
        self.tabs.setDocumentMode(True)
        self.panels: dict[str, QWidget] = {}
        for key, title, panel in PANELS:
            self.panels[key] = panel(self.session, self.runner)
            self.tabs.addTab(self.panels[key], title)
        self.setCentralWidget(self.tabs)
        self.job_status = JobStatus(self.runner)
        self.statusBar().addPermanentWidget(self.job_status)
        self.actions_by_name: dict[str, QAction] = {}
        self._build_actions()
        self._build_menus()
        self._connect()
        self._autosave_timer = QTimer(self)
        self._autosave_timer.setInterval(AUTOSAVE_MS)
        self._autosave_timer.timeout.connect(
            lambda: self.document.autosave_in_background(self.runner)
        )
        self._autosave_timer.start()
        self._update_title()
        self._restore_layout()

    # -- construction ----------------------------------------------------------------

    def _action(
        self, name: str, text: str, keys: list[str], slot: object, tip: str = ""
    ) -> QAction:
        action = QAction(text, self)
        action.setShortcuts([QKeySequence(k) for k in keys])
        action.setToolTip(f"{tip or text} ({keys[0]})" if keys else tip or text)
        action.triggered.connect(slot)
        self.actions_by_name[name] = action
        self.addAction(action)
        return action

    def _build_actions(self) -> None:
        a = self._action
        a(
            "new",
            "&New from photos…",
            ["Ctrl+N"],
            lambda: self.new_project(),
            "New project from photos",
        )
        a(
            "open",
            "&Open project…",
            ["Ctrl+O"],
            lambda: self.open_project(background=True),
            "Open a project folder",
        )
        a(
            "save",
            "&Save",
            ["Ctrl+S"],
            lambda: self.document.save_in_background(self.runner),
            "Save the project",
        )
        a("save_as", "Save &as…", ["Ctrl+Shift+S"], lambda: self.document.save_as())
        a("export", "&Export…", ["Ctrl+E"], self.export, "Export the animation")
        a("views", "&Views…", [], self.edit_views, "Set each view's axis and template")
        a("facing", "Review &facing…", [], self.review_facing, "Check which way each animal faces")
        a("quit", "&Quit", ["Ctrl+Q"], self.close)
        a("help", "&Keyboard shortcuts", ["F1"], self.show_help)
        undo = self.session.undo_stack.createUndoAction(self, "&Undo")
        undo.setShortcuts([QKeySequence("Ctrl+Z")])
        redo = self.session.undo_stack.createRedoAction(self, "&Redo")
        redo.setShortcuts([QKeySequence("Ctrl+Shift+Z"), QKeySequence("Ctrl+Y")])
        for name, action in (("undo", undo), ("redo", redo)):
            self.actions_by_name[name] = action
            self.addAction(action)
        for i, (key, title, _) in enumerate(PANELS):
            a(
                f"panel_{key}",
                f"&{title}",
                [f"Ctrl+{i + 1}"],
                lambda _=False, k=key: self.show_panel(k),
            )

    def _build_menus(self) -> None:
        acts = self.actions_by_name
        file_menu = self.menuBar().addMenu("&File")
        for name in ("new", "open"):
            file_menu.addAction(acts[name])
        self.recent_menu = file_menu.addMenu("Open &recent")
        file_menu.addSeparator()
        for name in ("save", "save_as", "export"):
            file_menu.addAction(acts[name])
        file_menu.addSeparator()
        file_menu.addAction(acts["quit"])
        edit_menu = self.menuBar().addMenu("&Edit")
        edit_menu.addAction(acts["undo"])
        edit_menu.addAction(acts["redo"])
        edit_menu.addSeparator()
        edit_menu.addAction(acts["views"])
        edit_menu.addAction(acts["facing"])
        view_menu = self.menuBar().addMenu("&Panels")
        for key, *_ in PANELS:
            view_menu.addAction(acts[f"panel_{key}"])
        self.menuBar().addMenu("&Help").addAction(acts["help"])
        toolbar = self.addToolBar("Main")
        toolbar.setObjectName("mainToolbar")
        toolbar.setMovable(False)
        for name in ("new", "open", "save", None, "undo", "redo", None, "export", "help"):
            toolbar.addSeparator() if name is None else toolbar.addAction(acts[name])
        self._update_recent()

    def _connect(self) -> None:
        stack = self.session.undo_stack
        stack.cleanChanged.connect(self._update_title)
        self.session.project_replaced.connect(self._update_title)
        self.document.folder_changed.connect(self._update_title)
        self.document.folder_changed.connect(self._update_recent)
        self.document.message.connect(self._show_message)
        fit_page = getattr(self.panels.get("skeleton"), "fit_page", None)
        if fit_page is not None:
            fit_page.message.connect(self._show_message)
        self.runner.failed.connect(self._on_job_failed)
        warning_relay.install().warned.connect(self._show_message)

    def _read_thumbnail_photos(self) -> None:
        """Read the photos for the thumbnails in the background: the panels show
        silhouettes until they come (the window never waits for a 24 MP decode)."""
        thumbnails.load_in_background(self.runner, self.session.project)

    def _show_message(self, text: str) -> None:
        self.statusBar().showMessage(text, 8000)

    def _on_job_failed(self, name: str, message: str) -> None:
        """A dialog for a failed job, unless the panel that started it shows the error."""
        if name.startswith(SHOWN_BY_THEIR_PANEL):
            first = message.splitlines()[0] if message else ""
            self._show_message(f"{name.capitalize()} failed: {first}")
            return
        self.show_error(f"{name.capitalize()} failed", message)

    # -- prompts (one method each, so tests can answer them) ---------------------------

    def show_error(self, title: str, message: str) -> None:
        """Show an error from the core as a readable dialog."""
        first, _, details = message.partition("\n\n")
        box = QMessageBox(
            QMessageBox.Icon.Warning, title, first, QMessageBox.StandardButton.Ok, self
        )
        if details:
            box.setDetailedText(details)
        box.exec()

    def ask_restore(self, entry: RecoveryEntry) -> bool:
        answer = QMessageBox.question(
            self,
            "Restore unsaved edits?",
            f"herdstudio did not close normally. Restore the unsaved edits of {entry.describe()}?",
        )
        return answer == QMessageBox.StandardButton.Yes

    def ask_views(self, photos: list[Path]) -> tuple[list[ViewAxis], list[str]] | None:
        dialog = ViewsDialog([str(p) for p in photos], self)
        if dialog.exec() != ViewsDialog.DialogCode.Accepted:
            return None
        return dialog.axes(), dialog.templates()

    def ask_save_folder(self) -> Path | None:
        return ask_folder(self, "Save the project in a folder (pick one, or type a new name)")

    def ask_save_changes(self) -> str:
        answer = QMessageBox.question(
            self,
            "Unsaved changes",
            "Save the changes to the project before closing?",
            QMessageBox.StandardButton.Save
            | QMessageBox.StandardButton.Discard
            | QMessageBox.StandardButton.Cancel,
        )
        return {
            QMessageBox.StandardButton.Save: "save",
            QMessageBox.StandardButton.Discard: "discard",
        }.get(answer, "cancel")

    # -- commands ----------------------------------------------------------------------

    def new_project(self, paths: list[Path] | None = None) -> bool:
        """Start a project from photos (asks for them if not given)."""
        if not self.document.maybe_close():
            return False
        if paths is None:
            files, _ = QFileDialog.getOpenFileNames(
                self,
                "Photos of the herd (one or two views)",
                "",
                "Photos (*.jpg *.jpeg *.png *.tif *.tiff *.bmp *.webp)",
            )
            paths = [Path(f) for f in files]
        return bool(paths) and self.document.new_from_photos(paths)

    def open_project(self, folder: Path | None = None, *, background: bool = False) -> bool:
        """Open a project folder (asks for it if not given); ``background`` (the menu's
        way) reads it in a worker and returns at once."""
        if not self.document.maybe_close():
            return False
        if folder is None:
            chosen = QFileDialog.getExistingDirectory(self, "Open a project folder")
            folder = Path(chosen) if chosen else None
        if folder is not None and background:
            self.document.open_in_background(Path(folder), self.runner)
            return True
        return folder is not None and self.document.open_project(folder)

    def show_panel(self, key: str) -> None:
        self.tabs.setCurrentWidget(self.panels[key])

    def show_help(self) -> None:
        HelpDialog(self).exec()

    def export(self) -> None:
        playback = getattr(self.panels.get("playback"), "export_settings", None)
        settings = playback() if callable(playback) else None
        ExportDialog(self.session, self.runner, self, settings=settings).exec()

    def review_facing(self) -> None:
        FacingReview(self.session, self).exec()

    def edit_views(self) -> None:
        views = list(self.session.project.views.values())
        if not views:
            return
        dialog = ViewsDialog(
            [v.image for v in views],
            self,
            axes=[v.axis for v in views],
            templates=[v.template for v in views],
        )
        if dialog.exec() == ViewsDialog.DialogCode.Accepted:
            set_views(self.session, dialog.axes(), dialog.templates())

    # -- title, recent, layout ---------------------------------------------------------

    def _update_title(self, *_: object) -> None:
        folder = self.session.project.folder
        name = folder.name if folder else "Untitled"
        self.setWindowTitle(f"{name}[*] — herdstudio")
        self.setWindowModified(not self.session.undo_stack.isClean())

    def _update_recent(self) -> None:
        self.recent_menu.clear()
        items = recent_projects(self.settings)
        for folder in items:
            action = self.recent_menu.addAction(folder)
            action.triggered.connect(
                lambda _=False, f=folder: self.open_project(Path(f), background=True)
            )
        self.recent_menu.setEnabled(bool(items))

    def _restore_layout(self) -> None:
        geometry = self.settings.value("window/geometry")
        if geometry is not None:
            self.restoreGeometry(geometry)
        else:
            self.resize(1400, 860)
        state = self.settings.value("window/state")
        if state is not None:
            self.restoreState(state)
        tab = self.settings.value("window/panel", 0, type=int)
        self.tabs.setCurrentIndex(int(tab) if 0 <= int(tab) < self.tabs.count() else 0)

    def save_layout(self) -> None:
        """Remember the window geometry, toolbar state and current panel."""
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState())
        self.settings.setValue("window/panel", self.tabs.currentIndex())
        self.settings.sync()

    def ask_save_template(self, name: str) -> str:
        answer = QMessageBox.question(
            self,
            "Unsaved template",
            f"Save the changes to the template {name!r} before closing?",
            QMessageBox.StandardButton.Save
            | QMessageBox.StandardButton.Discard
            | QMessageBox.StandardButton.Cancel,
        )
        return {
            QMessageBox.StandardButton.Save: "save",
            QMessageBox.StandardButton.Discard: "discard",
        }.get(answer, "cancel")

    def closeEvent(self, event: QCloseEvent) -> None:
        editor = getattr(self.panels.get("skeleton"), "editor", None)
        if not self.document.maybe_close() or not (
            editor is None or editor.maybe_close(self.ask_save_template)
        ):
            event.ignore()
            return
        self.save_layout()
        self._autosave_timer.stop()
        for name in list(self.runner.jobs):
            self.runner.cancel(name)
        self.runner.wait(5000)
        self.document.closed()
        event.accept()
