"""The playback panel: every view animating in sync, and the 2.5D view between them.

Which frame (and which in-between) to show at time t comes from the core's playback
model (``core.playback.Playback``); the sprites from ``core.sprites``. A QTimer only
asks for redraws; the time shown is read from a wall clock, so a late timer drops
frames instead of slowing the animation down (pyqtgraph's ImageView does the same).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from PySide6.QtCore import QPointF, Qt, QTimer
from PySide6.QtGui import QImage, QKeySequence, QShortcut
from PySide6.QtWidgets import (
    QHBoxLayout,
    QLabel,
    QVBoxLayout,
    QWidget,
)

from herdstudio.core.animate.playback import FrameRef, Playback, ViewFrame
from herdstudio.core.animate.sprite_set import SpriteSet
from herdstudio.core.errors import HerdstudioError
from herdstudio.core.pipeline import sprites_current
from herdstudio.core.project.model import Progress
from herdstudio.gui.panels.background import detached
from herdstudio.gui.panels.cycle_strip import ThumbStrip
from herdstudio.gui.panels.deferred import DeferredRefresh
from herdstudio.gui.panels.playback_controls import SCRUB_STEPS, PlaybackControls
from herdstudio.gui.panels.playback_frames import FrameImages, filmstrip_entries, prepare_morphs
from herdstudio.gui.panels.playback_hold import HoldEditor
from herdstudio.gui.panels.playback_overlay import skeleton_outline
from herdstudio.gui.panels.sprite_stage import SpriteStage, compose_aligned
from herdstudio.gui.panels.thumbnails import Thumbnails
from herdstudio.gui.session import Session
from herdstudio.gui.sprite_cache import SpriteCache
from herdstudio.gui.workers import JobRunner

PANEL_SPRITE_SIDE = 480
"""Sprites for the panel are built at most this large (exports use full size)."""
TICK_MS = 15
ONION_OPACITY = 0.28
"""How strongly the previous and next frames show through with onion skin on."""
WATCHED = ("views", "snapshots", "cycles", "fits", "link", "parameters")
"""Fields whose change rebuilds the sprites; a change of ``holds`` only retimes the playback."""
SPRITES_JOB, MORPH_JOB = "playback sprites", "playback in-betweens"


class PlaybackPanel(QWidget):
    """Play, pause, scrub, speed, loop mode, in-betweens, skeleton overlay, view angle."""

    def __init__(self, session: Session, runner: JobRunner, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.session = session
        self.runner = runner
        self.clock: Callable[[], float] = time.monotonic
        self.playback: Playback | None = None
        self.images: FrameImages | None = None
        self.sets: dict[str, SpriteSet] = {}
        self.current: FrameRef | None = None
        self.position = 0.0
        self._started_at: float | None = None
        self._resume_after_scrub = False
        self.timer = QTimer(self)
        self.timer.setInterval(TICK_MS)
        self.timer.timeout.connect(self._tick)
        self.stages: dict[str, SpriteStage] = {}
        self.thumbnails = Thumbnails(40)
        self.filmstrip = ThumbStrip(reorderable=False, icon=40)
        self.filmstrip.setToolTip("The first view's cycle; click a frame to show it")
        self.filmstrip.itemClicked.connect(self._on_film_clicked)
        self.stage_row = QHBoxLayout()
        self.blend_stage = SpriteStage("2.5D")
        self.message = QLabel()
        self.message.setObjectName("placeholder")
        self.message.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.controls = PlaybackControls()
        self.holds = HoldEditor(session, self.controls)
        self._deferred = DeferredRefresh(self, self._refresh, coalesce=True)
        self._connect_controls()
        self._build()
        session.changed.connect(self._on_changed)
        session.project_replaced.connect(self.reload)
        self.reload()

    # -- construction -------------------------------------------------------------------

    def _connect_controls(self) -> None:
        c = self.controls
        c.play_button.toggled.connect(self.set_playing)
        c.scrub.sliderPressed.connect(self._scrub_pressed)
        c.scrub.sliderReleased.connect(self._scrub_released)
        c.scrub.valueChanged.connect(self._scrubbed)
        c.speed.valueChanged.connect(self.set_speed)
        c.mode.currentIndexChanged.connect(lambda _i: self._rebuild_playback())
        c.inbetween.currentIndexChanged.connect(lambda _i: self._rebuild_playback())
        c.overlay.toggled.connect(lambda _on: self._show())
        c.onion.toggled.connect(lambda _on: self._show())
        c.onion_range.valueChanged.connect(lambda _v: self._show())
        c.zoom.currentIndexChanged.connect(lambda _i: self._set_zoom(c.zoom.currentData()))
        c.angle.valueChanged.connect(lambda _v: self._show())
        c.hold_view.currentIndexChanged.connect(lambda _i: self._show())
        for key, slot in (
            ("Space", c.play_button.toggle),
            ("Right", lambda: self.step(1)),
            ("Left", lambda: self.step(-1)),
            ("Home", lambda: self.seek_phase(0.0)),
        ):
            shortcut = QShortcut(QKeySequence(key), self)
            shortcut.setContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
            shortcut.activated.connect(slot)

    def _build(self) -> None:
        c = self.controls
        stages = QWidget()
        stages.setLayout(self.stage_row)
        self.blend_box = QWidget()
        blend_box = QVBoxLayout(self.blend_box)
        blend_box.setContentsMargins(0, 0, 0, 0)
        blend_box.addWidget(self.blend_stage, 1)
        blend_box.addLayout(c.angle_row())
        top = QHBoxLayout()
        top.addWidget(stages, 2)
        top.addWidget(self.blend_box, 1)
        layout = QVBoxLayout(self)
        layout.addWidget(self.message)
        layout.addLayout(top, 1)
        layout.addWidget(self.filmstrip)
        layout.addWidget(c)

    # -- model ------------------------------------------------------------------------------

    def reload(self) -> None:
        """Rebuild the sprites (in the background) for the views that have a cycle."""
        project = self.session.project
        views = [v for v in project.views if v in project.cycles and project.cycles[v].order]
        if not views:
            self._set_sets({}, "Order the snapshots on the Graph panel to see them play")
            return
        sets, side = self.sets, PANEL_SPRITE_SIDE
        stale = [
            v
            for v in views
            if v not in sets or not sprites_current(project, sets[v], max_side=side)
        ]
        if not stale:
            self._set_sets({v: self.sets[v] for v in views})
            return
        copy, cache = detached(project), SpriteCache()

        def work(progress: Progress) -> dict[str, SpriteSet]:
            built = {}
            for k, view in enumerate(views):
                if view in stale:
                    built[view] = cache.kept_or_built(copy, view, PANEL_SPRITE_SIDE)
                progress(k + 1, len(views))
            return built

        self.message.setText("Preparing the sprites…")
        self.runner.run(SPRITES_JOB, work, lambda built: self._sprites_built(views, built))

    def _sprites_built(self, views: list[str], built: dict[str, SpriteSet]) -> None:
        sets = {v: built.get(v) or self.sets.get(v) for v in views}
        self._set_sets({v: s for v, s in sets.items() if s is not None})

    def _set_sets(self, sets: dict[str, SpriteSet], message: str = "") -> None:
        self.sets = sets
        self.images = FrameImages(sets) if sets else None
        self.message.setText(message)
        self.message.setVisible(bool(message))
        self._make_stages()
        self._rebuild_playback()

    def _fill_filmstrip(self) -> None:
        project = self.session.project
        frames = self.playback.tracks[0].frames if self.playback else ()
        holds = self.playback.tracks[0].holds if self.playback else ()
        sets = self.sets.get(self.playback.tracks[0].view) if self.playback else None
        doubtful = sets.doubtful if sets is not None else {}
        thumb = lambda sid: self.thumbnails.get(project, sid)  # noqa: E731
        self.filmstrip.set_items(filmstrip_entries(frames, thumb, doubtful, holds))
        self.filmstrip.setVisible(bool(frames))

    def _on_film_clicked(self, item) -> None:
        if self.playback is None:
            return
        track = self.playback.tracks[0]
        index = track.frames.index(item.data(Qt.ItemDataRole.UserRole))
        step = self.playback.sequence(track.view).index(index)
        self.set_playing(False)
        self.seek_phase(self.playback.step_start(track.view, step))

    def _make_stages(self) -> None:
        for stage in self.stages.values():
            stage.deleteLater()
        self.stages = {}
        for view in self.sets:
            stage = SpriteStage(view)
            self.stages[view] = stage
            self.stage_row.addWidget(stage, 1)

    def _rebuild_playback(self, keep_frame: bool = False) -> None:
        """A new playback model from the project, continuing at the same phase (or, paused
        with ``keep_frame``, on the same step of the hold's view: a hold retimes the cycle)."""
        phase = self.playback.phase_at(self.position) if self.playback else 0.0
        kept = self.current.views.get(self.holds.view) if keep_frame and self.current else None
        if not self.sets:
            self.playback, self.current = None, None
            self._fill_filmstrip()
            self._enable(False)
            return
        try:
            playback = Playback.from_project(
                self.session.project,
                views=list(self.sets),
                speed=self.controls.speed.value(),
                mode=self.controls.mode.currentData(),
                inbetween=self.controls.inbetween.currentData(),
            )
        except HerdstudioError as error:
            self.playback, self.current = None, None
            self.message.setText(str(error))
            self.message.show()
            self._fill_filmstrip()
            self._enable(False)
            return
        self.playback = playback
        self.holds.set_views(playback.views)
        self._fill_filmstrip()
        if kept is not None and not self.playing and kept.view in playback.views:
            phase = playback.step_start(kept.view, kept.step)
        self._restart_clock(phase * playback.period)
        span = round(playback.axis_angle)
        self.blend_box.setVisible(len(playback.tracks) > 1)
        self.controls.angle.setEnabled(len(playback.tracks) > 1 and span > 0)
        self.controls.angle.setRange(0, max(span, 1))
        self._enable(True)
        if self.controls.inbetween.currentData() == "morph":
            self._prepare_morphs()
        self._show()

    def _enable(self, on: bool) -> None:
        self.controls.set_enabled(on)
        if not on:
            self.controls.play_button.setChecked(False)

    # -- the clock --------------------------------------------------------------------------

    def set_playing(self, playing: bool) -> None:
        """Start or stop the animation (the Play button's state follows)."""
        if self.controls.play_button.isChecked() != playing:
            self.controls.play_button.setChecked(playing)
            return
        self.controls.play_button.setText("Pause" if playing else "Play")
        if playing and self.playback is not None:
            self._started_at = self.clock()
            self.timer.start()
        else:
            self._sync_position()
            self._started_at = None
            self.timer.stop()
        self.holds.show(self.playback, self.current, self.playing)

    @property
    def playing(self) -> bool:
        return self.timer.isActive()

    def export_settings(self) -> dict[str, object]:
        """What the export dialog starts from: the speed, mode and in-betweens played here,
        and the sprites shown (the sheet preview packs them)."""
        c = self.controls
        return {
            "speed": c.speed.value(),
            "mode": c.mode.currentData(),
            "inbetween": c.inbetween.currentData(),
            "sprites": dict(self.sets),  # for the sheet preview
        }

    def set_speed(self, speed: float) -> None:
        """Change the speed without a jump in the animation."""
        if self.playback is None:
            return
        self._sync_position()
        self.playback = self.playback.with_speed(speed, at=self.position)
        self._restart_clock(self.position)

    def step(self, frames: int) -> None:
        """Pause and move by whole frames of the first view."""
        if self.playback is None:
            return
        self.set_playing(False)
        view = self.playback.views[0]
        step = self.playback.frame_at(self.position).views[view].step + frames
        self.seek_phase(self.playback.step_start(view, step))

    def seek_phase(self, phase: float) -> None:
        """Show the cycle at ``phase`` in [0, 1)."""
        if self.playback is None:
            return
        shift = (phase - self.playback.phase_at(self.position)) % 1.0
        self._restart_clock(self.position + shift * self.playback.period)
        self._show()

    def _restart_clock(self, position: float) -> None:
        """Continue from ``position`` (playback seconds), now."""
        self.position = position
        if self._started_at is not None:
            self._started_at = self.clock()

    def _sync_position(self) -> None:
        if self._started_at is not None:
            now = self.clock()
            self.position += now - self._started_at
            self._started_at = now

    def _tick(self) -> None:
        self._sync_position()
        self._show()

    # -- drawing ----------------------------------------------------------------------------

    def _show(self) -> None:
        if self.playback is None or self.images is None:
            self.current = None
            self.holds.show(None, None, False)
            return
        ref = self.playback.frame_at(self.position)
        self.current = ref
        mode = self.controls.inbetween.currentData()
        shown: dict[str, QImage] = {}
        for view, frame in ref.views.items():
            image = self.images.frame(frame, mode)
            shown[view] = image
            count = len(self.playback.tracks[self.playback.views.index(view)].frames)
            outlines, joints = self._overlay(view, frame.snapshot_id)
            layers = [*self._onion_layers(view, frame), (image, 1.0)]
            self.stages[view].show_frame(
                layers, f"frame {frame.index + 1}/{count}", outlines, joints
            )
        self._show_blend(shown)
        first = ref.views[self.playback.views[0]]
        if self.filmstrip.currentRow() != first.index:
            self.filmstrip.blockSignals(True)
            self.filmstrip.setCurrentRow(first.index)
            self.filmstrip.blockSignals(False)
        self.controls.scrub.blockSignals(True)
        self.controls.scrub.setValue(int(ref.phase * SCRUB_STEPS) % SCRUB_STEPS)
        self.controls.scrub.blockSignals(False)
        period = self.playback.period
        self.controls.time_label.setText(f"{ref.phase * period:.2f} / {period:.2f} s")
        self.holds.show(self.playback, ref, self.playing)

    def _onion_layers(self, view: str, frame: ViewFrame) -> list[tuple[QImage, float]]:
        """The ``onion_range`` frames before and after this one, fainter with distance
        (Aseprite's onion skin), when onion skin is on; the farthest are drawn first."""
        if not self.controls.onion.isChecked() or self.playback is None or self.images is None:
            return []
        frames = self.playback.tracks[self.playback.views.index(view)].frames
        layers, seen = [], {frame.index}
        for distance in range(self.controls.onion_range.value(), 0, -1):
            for index in (
                (frame.index - distance) % len(frames),
                (frame.index + distance) % len(frames),
            ):
                if index in seen:
                    continue
                seen.add(index)
                sid = frames[index]
                still = ViewFrame(view, index, index, 0.0, sid, sid, frame.step)
                layers.append((self.images.frame(still, "none"), ONION_OPACITY / distance))
        return layers

    def _set_zoom(self, zoom: int) -> None:
        """Every stage at this whole zoom (nearest-neighbour pixels; 0: fit the stage)."""
        for stage in [*self.stages.values(), self.blend_stage]:
            stage.set_zoom(zoom)

    def _show_blend(self, shown: dict[str, QImage]) -> None:
        mix = self.playback.view_mix(self.controls.angle.value())
        self.controls.angle_label.setText(f"{mix.angle:.0f}°")
        composed = compose_aligned(
            [
                (shown[v], weight, QPointF(*self.sets[v].anchor_xy))
                for v, weight in mix.weights.items()
                if v in shown
            ]
        )
        names = " + ".join(f"{v} {w:.0%}" for v, w in mix.weights.items() if w > 0.003)
        self.blend_stage.show_frame([(composed, 1.0)], names)

    def _overlay(self, view: str, snapshot_id: str) -> tuple[list, list]:
        if not self.controls.overlay.isChecked():
            return [], []
        return skeleton_outline(self.session.project, self.sets[view], snapshot_id)

    # -- controls ---------------------------------------------------------------------------

    def _scrub_pressed(self) -> None:
        self._resume_after_scrub = self.playing
        self.set_playing(False)

    def _scrub_released(self) -> None:
        if self._resume_after_scrub:
            self.set_playing(True)

    def _scrubbed(self, value: int) -> None:
        self.seek_phase(value / SCRUB_STEPS)

    def _prepare_morphs(self) -> None:
        if self.images is None or self.images.morphs or self.playback is None:
            return
        images, sets, playback = self.images, dict(self.sets), self.playback

        def done(table) -> None:
            if self.images is images:
                images.morphs = table
                self._show()

        self.runner.run(MORPH_JOB, lambda progress: prepare_morphs(sets, playback, progress), done)

    def _on_changed(self, field: str, _key: str) -> None:
        if field in WATCHED or field == "holds":
            self._deferred.request(full=field in WATCHED)

    def _refresh(self, full: bool) -> None:
        """Rebuild the sprites after a change of what they show; else only retime."""
        if full:
            self.reload()
        else:
            self._rebuild_playback(keep_frame=True)

    def hideEvent(self, event) -> None:
        self.set_playing(False)
        super().hideEvent(event)
