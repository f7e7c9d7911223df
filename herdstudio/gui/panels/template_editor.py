"""The template editor: start from a built-in template or a file, edit it, save it as JSON.

The template being edited is a document of its own (it is not in the project until a
view uses it), but its edits go through ``Session.edit_outside``, so Ctrl+Z undoes a
joint drag like any other edit. Each edit swaps one immutable ``Template`` for another;
an open swaps an ``Opened`` (the template, its file, the status line) to show it as it was.

The skeleton is 3-D, so it is shown in three orthographic views side by side (side,
top, front), each draggable in its own plane (see ``template_canvas``). Mirrored joints
move together unless "Mirror edits" is off (a move then unpairs the joint). Edits keep
every view's framing; only opening a template frames it.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFileDialog,
    QFrame,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QPushButton,
    QScrollArea,
    QSplitter,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.errors import HerdstudioError
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.pose.template_json import builtin_templates, load_template, template_to_json
from herdstudio.core.project.disk.atomic import atomic_write_json
from herdstudio.core.project.model import NAMED_AXES
from herdstudio.core.project.outputs import check_template_output
from herdstudio.gui.panels import template_edits as edits
from herdstudio.gui.panels.template_canvas import TemplateCanvas
from herdstudio.gui.panels.template_form import JointForm
from herdstudio.gui.session import Session

MAX_TREE_WIDTH = 420
"""The joint tree grows to show whole names, up to this width (then it scrolls)."""


@dataclass(frozen=True)
class Opened:
    """What an open shows, and its undo shows again: the template, its file, the status."""

    template: Template
    path: Path | None
    status: str


class TemplateEditor(QWidget):
    """Joint tree, the template drawn at rest, the selected joint's properties."""

    template_saved = Signal(str)
    """The path a template was saved to."""

    def __init__(self, session: Session, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self.template: Template | None = None
        self.saved: Template | None = None
        """The template as last opened or saved: edits since then are unsaved."""
        self.path: Path | None = None
        self.selected: str | None = None
        self._items: dict[str, QTreeWidgetItem] = {}
        self.source = QComboBox()
        self.source.addItems(builtin_templates())
        self.source.setToolTip("Start from a built-in template")
        self.name_edit = QLineEdit()
        self.name_edit.setToolTip("The template's name (also the default file name)")
        self.description = QLineEdit()
        self.description.setPlaceholderText("What this skeleton is for (saved with it)")
        self.mirror_link = QCheckBox("Mirror edits")
        self.mirror_link.setChecked(True)
        self.mirror_link.setToolTip(
            "Move a joint's left/right partner with it, mirrored; off: a move unpairs them"
        )
        self.open_button = QPushButton("Open…")
        self.save_button = QPushButton("Save as…")
        self.tree = QTreeWidget()
        self.tree.setHeaderLabels(["Joint"])
        self.tree.header().setStretchLastSection(False)
        self.tree.header().setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        self.tree.setIndentation(14)
        self.tree.setEditTriggers(QTreeWidget.EditTrigger.DoubleClicked)
        self.add_button = QPushButton("Add child")
        self.remove_button = QPushButton("Remove")
        self.canvases = {axis: TemplateCanvas(axis=axis) for axis in NAMED_AXES}
        self.canvas = self.canvases["side"]
        self.form = JointForm()
        self.status = QLabel()
        self.status.setWordWrap(True)
        self._build()
        self._connect()
        if self.source.count():
            self.load(self.source.currentText(), undoable=False)

    def _build(self) -> None:
        bar = QHBoxLayout()
        bar.addWidget(QLabel("Template"))
        bar.addWidget(self.source)
        bar.addWidget(self.open_button)
        bar.addWidget(self.save_button)
        bar.addWidget(QLabel("Name"))
        bar.addWidget(self.name_edit)
        bar.addWidget(self.description, 1)
        bar.addWidget(self.mirror_link)
        hint = QLabel(
            "Drag a joint to move it in that view · Ctrl+drag: without its children · "
            "Shift+drag or drag on empty canvas: add a child bone · click again: next joint below"
        )
        hint.setObjectName("hint")
        hint.setWordWrap(True)
        left = QVBoxLayout()
        left.addWidget(self.tree, 1)
        buttons = QHBoxLayout()
        buttons.addWidget(self.add_button)
        buttons.addWidget(self.remove_button)
        left.addLayout(buttons)
        right = QVBoxLayout()
        right.addWidget(self.form)
        right.addWidget(self.status)
        right.addStretch(1)
        tree_pane, form_pane = QWidget(), QWidget()
        tree_pane.setLayout(left)
        form_pane.setLayout(right)
        form_scroll = QScrollArea()
        form_scroll.setWidget(form_pane)
        form_scroll.setWidgetResizable(True)
        form_scroll.setFrameShape(QFrame.Shape.NoFrame)
        form_scroll.setMinimumWidth(360)
        views = QSplitter()
        for axis, canvas in self.canvases.items():
            pane = QWidget()
            column = QVBoxLayout(pane)
            column.setContentsMargins(0, 0, 0, 0)
            column.addWidget(QLabel(f"{axis.capitalize()} view"))
            column.addWidget(canvas, 1)
            views.addWidget(pane)
        splitter = QSplitter()
        for pane in (tree_pane, views, form_scroll):
            splitter.addWidget(pane)
        splitter.setStretchFactor(1, 1)
        splitter.setSizes([180, 900, 420])
        main = QVBoxLayout(self)
        main.addLayout(bar)
        main.addWidget(hint)
        main.addWidget(splitter, 1)

    def _connect(self) -> None:
        self.source.activated.connect(lambda _i: self.load(self.source.currentText()))
        self.name_edit.editingFinished.connect(
            lambda: self._set_template_field("name", self.name_edit.text())
        )
        self.description.editingFinished.connect(
            lambda: self._set_template_field("description", self.description.text())
        )
        self.open_button.clicked.connect(self._open_dialog)
        self.save_button.clicked.connect(self._save_dialog)
        self.add_button.clicked.connect(self.add_child)
        self.remove_button.clicked.connect(self.remove_selected)
        self.tree.currentItemChanged.connect(self._on_tree_current)
        self.tree.itemChanged.connect(self._on_tree_renamed)
        for canvas in self.canvases.values():
            canvas.joint_selected.connect(self.select)
            canvas.joint_moved.connect(lambda name, offset: self.move_joint(name, offset))
            canvas.joint_moved_alone.connect(
                lambda name, offset: self.move_joint(name, offset, keep_children=True)
            )
            canvas.child_requested.connect(self._add_child_at)
        self.form.changed.connect(self._on_form_changed)
        self.form.refused.connect(self._show_error)

    # -- document ---------------------------------------------------------------------

    def load(self, name_or_path: str | Path, *, undoable: bool = True) -> bool:
        """Start editing a built-in template (by name) or a template file."""
        try:
            template = load_template(name_or_path)
        except HerdstudioError as error:
            self._show_error(str(error))
            return False
        is_file = isinstance(name_or_path, Path) or str(name_or_path).endswith(".json")
        path = Path(name_or_path) if is_file else None
        self.selected = template.root
        if undoable and self.template is not None:
            text = f"Open template {Path(name_or_path).name if is_file else name_or_path}"
            back = f"Undone: {text}; back to {self.template.name}."
            before = Opened(self.template, self.path, back)
            after = Opened(template, path, f"Loaded {template.source or template.name}")
            self.session.edit_outside(text, self.show_opened, before, after)
        else:
            self.show_opened(Opened(template, path, f"Loaded {name_or_path}"))
        self.saved = template
        return True

    def show_opened(self, opened: Opened) -> None:
        """Show an opened template with its file, framed, and its status line."""
        self.path = opened.path
        self.set_template(opened.template)
        self.show_source(opened.template)
        self.frame_all()
        self.status.setText(opened.status)

    def show_source(self, template: Template) -> None:
        """Show in the combo the built-in template ``template`` came from (blank if a file)."""
        index = self.source.findText(template.source) if self.path is None else -1
        self.source.setCurrentIndex(index)

    @property
    def modified(self) -> bool:
        """Whether the template has edits not saved to a file (nor just opened)."""
        return self.template is not None and self.template is not self.saved

    def maybe_close(self, ask: Callable[[str], str]) -> bool:
        """Ask to save unsaved template edits (``ask(name)`` answers "save", "discard" or
        "cancel"); False if the user cancels closing."""
        if not self.modified:
            return True
        answer = ask(self.template.name)
        if answer == "save":
            return self._save_dialog() if self.path is None else self._save_to(self.path)
        return answer == "discard"

    def open_template(self, template: Template) -> None:
        """Start editing a loaded template (not an undo step); its file is its ``source``."""
        source, self.selected = template.source, template.root
        path = Path(source) if source.endswith(".json") else None
        self.show_opened(
            Opened(template, path, f"Editing {template.name} ({source or 'not saved'})")
        )
        self.saved = template

    def save(self, path: str | Path) -> Path:
        """Write the template as JSON (atomically); later saves default to this file."""
        if self.template is None:
            raise HerdstudioError("there is no template to save")
        path = Path(path)
        if path.suffix != ".json":
            path = path.with_suffix(".json")
        check_template_output(path, self.session.project)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_json(path, template_to_json(self.template))
        self.path = path
        self.saved = self.template
        self.status.setText(f"Saved {path}")
        self.template_saved.emit(str(path))
        return path

    def set_template(self, template: Template) -> None:
        """Show ``template`` (used by load, undo and redo; its file stays ``path``)."""
        self.template = template
        self._fill_tree()
        for canvas in self.canvases.values():
            canvas.show_template(template, reframe=False)
        self.name_edit.setText(template.name)
        self.description.setText(template.description)
        if self.selected not in template.names:
            self.selected = template.root
        self.select(self.selected)

    def apply(
        self, text: str, edit: Callable[..., object], *args: object, **kwargs: object
    ) -> bool:
        """Run one template edit as an undo step; show its error and change nothing if bad."""
        if self.template is None:
            return False
        try:
            after = edit(self.template, *args, **kwargs)
        except HerdstudioError as error:
            self._show_error(str(error))
            self.set_template(self.template)  # the widgets show it again
            return False
        if isinstance(after, tuple):
            after, self.selected = after
        if template_to_json(after) == template_to_json(self.template):
            return False  # an entry confirmed unchanged is not an undo step
        self.session.edit_outside(text, self.set_template, self.template, after)
        self.status.setText("")
        return True

    # -- actions ----------------------------------------------------------------------

    def select(self, name: str | None) -> None:
        """Make ``name`` the joint shown in the form, the tree and the canvas."""
        self.selected = name
        for canvas in self.canvases.values():
            canvas.select(name)
        self.form.show_joint(self.template, name)
        item = self._items.get(name) if name else None
        if item is not None and self.tree.currentItem() is not item:
            self.tree.blockSignals(True)
            self.tree.setCurrentItem(item)
            self.tree.blockSignals(False)
        root = self.template.root if self.template else None
        self.remove_button.setEnabled(name is not None and name != root)

    def add_child(self) -> None:
        """Add a joint below the selected one."""
        if self.selected is not None:
            self.apply(f"Add a joint to {self.selected}", edits.add_joint, self.selected)

    def frame_all(self) -> None:
        """Frame the whole skeleton in every view (on open; edits never re-frame)."""
        for canvas in self.canvases.values():
            canvas.show_template(self.template, reframe=True)

    def move_joint(self, name: str, offset: tuple, *, keep_children: bool = False) -> bool:
        """Move a joint at rest (mirrored partner too, if linked), as one undo step."""
        linked = self.mirror_link.isChecked()
        text = f"Move joint {name}" + (" alone" if keep_children else "")
        return self.apply(
            text, edits.set_offset, name, offset, keep_children=keep_children, linked=linked
        )

    def _add_child_at(self, parent: str, offset: tuple) -> None:
        self.apply(f"Add a bone to {parent}", edits.add_child, parent, offset)

    def _set_template_field(self, field: str, value: str) -> None:
        if self.template is not None and getattr(self.template, field) != value.strip():
            label = "Rename the template" if field == "name" else "Describe the template"
            self.apply(label, edits.set_template_fields, **{field: value.strip()})

    def _show_error(self, message: str) -> None:
        self.status.setText(f"<span style='color:#e06060'>{html.escape(message)}</span>")

    def remove_selected(self) -> None:
        """Remove the selected joint (its children move up to its parent)."""
        if self.selected is not None:
            self.apply(f"Remove joint {self.selected}", edits.remove_joint, self.selected)

    def _on_form_changed(self, name: str, field: str, value: object) -> None:
        if field == "name":
            if value != name and self.apply(f"Rename {name}", edits.rename_joint, name, value):
                self.select(str(value))
        elif field == "offset":
            self.apply(f"Move joint {name}", edits.set_offset, name, value)
        elif field == "mirror":
            self.apply(f"Mirror {name}", edits.set_mirror, name, value)
        else:
            self.apply(f"Set {field} of {name}", edits.set_joint_fields, name, **{field: value})

    # -- tree ---------------------------------------------------------------------------

    def _fill_tree(self) -> None:
        self.tree.blockSignals(True)
        self.tree.clear()
        self._items = {}
        for joint in self.template.joints if self.template else ():
            parent = self._items.get(joint.parent) if joint.parent else None
            item = QTreeWidgetItem(parent or self.tree, [joint.name])
            item.setFlags(item.flags() | Qt.ItemFlag.ItemIsEditable)
            item.setData(0, Qt.ItemDataRole.UserRole, joint.name)
            self._items[joint.name] = item
        self.tree.expandAll()
        self.tree.blockSignals(False)
        self._fit_tree_width()

    def _fit_tree_width(self) -> None:
        """Make the joint tree wide enough for its deepest, longest name (never clipped)."""
        self.tree.resizeColumnToContents(0)
        scroll = self.tree.verticalScrollBar().sizeHint().width()
        needed = self.tree.header().sectionSize(0) + 2 * self.tree.frameWidth() + scroll + 4
        self.tree.setMinimumWidth(min(needed, MAX_TREE_WIDTH))

    def _on_tree_current(self, item: QTreeWidgetItem | None, _old: object) -> None:
        if item is not None:
            self.select(item.data(0, Qt.ItemDataRole.UserRole))

    def _on_tree_renamed(self, item: QTreeWidgetItem, _column: int) -> None:
        old = item.data(0, Qt.ItemDataRole.UserRole)
        new = item.text(0).strip()
        if new != old and self.apply(f"Rename {old}", edits.rename_joint, old, new):
            self.select(new)
        else:
            self._fill_tree()

    def _open_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open template", "", "Templates (*.json)")
        if path:
            self.load(Path(path))

    def save_folder(self) -> Path:
        """Where Save as… starts: the project's ``templates/`` folder (else the home folder)."""
        folder = self.session.project.folder
        return Path(folder) / "templates" if folder is not None else Path.home()

    def _save_dialog(self) -> bool:
        folder = self.save_folder()
        if folder.parent.is_dir():
            folder.mkdir(exist_ok=True)
        start = str(self.path or folder / f"{self.template.name}.json")
        path, _ = QFileDialog.getSaveFileName(self, "Save template", start, "Templates (*.json)")
        return bool(path) and self._save_to(Path(path))

    def _save_to(self, path: Path) -> bool:
        try:
            self.save(path)
        except (HerdstudioError, OSError) as error:
            self._show_error(str(error))
            return False
        return True
