"""The status bar's job indicator: what runs in the background, its progress, and Stop."""

from __future__ import annotations

from PySide6.QtWidgets import QHBoxLayout, QLabel, QProgressBar, QToolButton, QWidget

from herdstudio.gui.workers import JobRunner


class JobStatus(QWidget):
    """Shows the most recent running job of ``runner`` with a progress bar and a Stop button."""

    def __init__(self, runner: JobRunner, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.runner = runner
        self.label = QLabel()
        self.bar = QProgressBar()
        self.bar.setFixedWidth(160)
        self.bar.setTextVisible(False)
        self.bar.setMaximumHeight(14)
        self.stop = QToolButton()
        self.stop.setText("Stop")
        self.stop.setToolTip("Cancel the work running in the background")
        self.stop.clicked.connect(self.cancel)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 4, 0)
        layout.addWidget(self.label)
        layout.addWidget(self.bar)
        layout.addWidget(self.stop)
        self._current = ""
        runner.started.connect(self._on_started)
        runner.progress.connect(self._on_progress)
        runner.finished.connect(self._on_finished)
        self.setVisible(False)

    @property
    def current(self) -> str:
        """Name of the job shown, "" if none."""
        return self._current

    def cancel(self) -> None:
        """Cancel the job shown."""
        if self._current:
            self.runner.cancel(self._current)

    def _on_started(self, name: str) -> None:
        self._current = name
        self.label.setText(f"{name.capitalize()}…")
        self.bar.setRange(0, 0)
        self.setVisible(True)

    def _on_progress(self, name: str, done: int, total: int) -> None:
        if name == self._current and total > 0:
            self.bar.setRange(0, total)
            self.bar.setValue(done)

    def _on_finished(self, name: str) -> None:
        if name != self._current:
            return
        running = list(self.runner.jobs)
        if running:
            self._on_started(running[-1])
        else:
            self._current = ""
            self.setVisible(False)
