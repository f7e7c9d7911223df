"""The skeleton panel: fit skeletons to the snapshots, and design the template.

Two pages: **Fit** (``fit_page.FitPage``: each snapshot with its fitted skeleton and IoU,
fit all, drag a bone, lock joints, refit the rest, the two views' link) and **Template**
(``template_editor.TemplateEditor``: joints, rest offsets, widths, limits, mirrors, JSON).
"Use for view" makes the edited template the current view's template.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QTabWidget, QVBoxLayout, QWidget

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.pose.posing import view_template
from herdstudio.core.pose.template_json import builtin_templates, load_template, template_to_json
from herdstudio.gui.panels.deferred import DeferredRefresh
from herdstudio.gui.panels.fit_page import FitPage
from herdstudio.gui.panels.template_editor import TemplateEditor
from herdstudio.gui.session import Session
from herdstudio.gui.workers import JobRunner


class SkeletonPanel(QWidget):
    """Fit page and template editor as two tabs."""

    def __init__(self, session: Session, runner: JobRunner, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self.runner = runner
        self.fit_page = FitPage(session, runner)
        self.editor = TemplateEditor(session)
        self.use_button = QPushButton("Use for view")
        self.use_button.setToolTip("Make this template the template of the view on the Fit page")
        self.use_button.clicked.connect(self.use_template_for_view)
        self.use_status = QLabel()
        template_page = QWidget()
        bar = QHBoxLayout()
        bar.addWidget(self.use_button)
        bar.addWidget(self.use_status, 1)
        column = QVBoxLayout(template_page)
        column.addWidget(self.editor, 1)
        column.addLayout(bar)
        self.tabs = QTabWidget()
        self.tabs.addTab(self.fit_page, "Fit")
        self.tabs.addTab(template_page, "Template")
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.tabs)
        self.fit_page.view_box.currentIndexChanged.connect(lambda _i: self._name_use_button())
        self._template_load = DeferredRefresh(
            template_page, lambda _full: self._load_view_template()
        )
        session.project_replaced.connect(self._on_replaced)
        self._load_view_template()

    def _on_replaced(self) -> None:
        """Another project: its first view's template opens once the Template tab is shown
        (drawing it costs the window a moment, on every open)."""
        self._template_load.request()
        self._name_use_button()

    def select_snapshot(self, snapshot_id: str) -> None:
        """Show a snapshot and its fit."""
        self.fit_page.select_snapshot(snapshot_id)

    def _load_view_template(self) -> None:
        """Open the first view's template in the editor (when a project is opened)."""
        view_id = self.fit_page.view_id
        if view_id is not None:
            try:
                template = view_template(self.session.project, view_id)
            except HerdstudioError as error:
                self.use_status.setText(str(error))
            else:
                self.editor.open_template(template)
        self._name_use_button()

    def _name_use_button(self) -> None:
        view_id = self.fit_page.view_id
        self.use_button.setEnabled(view_id is not None)
        self.use_button.setText(f"Use for view {view_id}" if view_id else "Use for view")

    def use_template_for_view(self) -> bool:
        """Point the current view at the edited template (a built-in name or its file)."""
        project, view_id, editor = self.session.project, self.fit_page.view_id, self.editor
        if view_id is None or editor.template is None:
            return False
        reference = self._template_reference()
        if reference is None:
            self.use_status.setText("Save the edited template first (Save as…).")
            return False
        view = project.views[view_id]
        if view.template != reference:
            new = dataclasses.replace(view, template=reference)
            self.session.edit(
                f"Use template {editor.template.name} for {view_id}", [("views", view_id, new)]
            )
        self.use_status.setText(f"View {view_id} uses {reference}; refit to apply it.")
        return True

    def _template_reference(self) -> str | None:
        """How a view names the edited template: a built-in name, or its saved file."""
        editor, folder = self.editor, self.session.project.folder
        template = editor.template
        if editor.path is None:
            builtin = template.name in builtin_templates()
            same = builtin and template_to_json(load_template(template.name)) == template_to_json(
                template
            )
            return template.name if same else None
        if template_to_json(load_template(editor.path)) != template_to_json(template):
            return None
        path = Path(editor.path).resolve()
        if folder is not None and path.is_relative_to(Path(folder).resolve()):
            return path.relative_to(Path(folder).resolve()).as_posix()
        return str(path)
