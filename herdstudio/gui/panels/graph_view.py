"""The snapshot graph drawn with pyqtgraph: thumbnail nodes, shaded edges, the cycle path.

Only drawing lives here. Positions come from ``core.layout.classical_mds``, the cycle,
outliers and extremes from the core's ``Cycle``; the view reports clicks and context-menu
requests on nodes and lets the panel decide what they mean.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPoint, QPointF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QPen, QPixmap
from PySide6.QtWidgets import (
    QGraphicsEllipseItem,
    QGraphicsItem,
    QGraphicsPixmapItem,
    QGraphicsSimpleTextItem,
    QWidget,
)

from herdstudio.core.order.layout import separate_nodes

CYCLE_COLOR = QColor(37, 118, 232)
EXTREME_COLOR = QColor(236, 152, 28)
OUTLIER_COLOR = QColor(214, 60, 60)
EXCLUDED_COLOR = QColor(150, 150, 150)
EDGE_COLOR = QColor(150, 160, 175)
NODE_FILL = QColor(212, 215, 221, 240)
"""A light card behind each cut-out: dark animals read well on it, on a dark view."""
SHADE_LEVELS = 6
NEIGHBOURS = 4
"""Edges drawn per node: its nearest neighbours (a full graph of N = 50 is a hairball)."""


@dataclass
class GraphScene:
    """Everything the view draws, already computed by the core."""

    ids: tuple[str, ...]
    positions: np.ndarray
    distances: np.ndarray
    thumbnails: Mapping[str, QPixmap]
    order: tuple[str, ...] = ()
    closed: bool = False
    outliers: frozenset[str] = frozenset()
    extremes: tuple[str, ...] = ()
    excluded: frozenset[str] = frozenset()
    names: Mapping[str, str] = field(default_factory=dict)


def edge_pairs(distances: np.ndarray, neighbours: int = NEIGHBOURS) -> list[tuple[int, int]]:
    """The union of every node's ``neighbours`` nearest-neighbour edges, as (i, j), i < j."""
    n = distances.shape[0]
    pairs: set[tuple[int, int]] = set()
    for i in range(n):
        row = np.where(np.arange(n) == i, np.inf, distances[i])
        for j in np.argsort(row, kind="stable")[: min(neighbours, n - 1)]:
            pairs.add((min(i, int(j)), max(i, int(j))))
    return sorted(pairs)


_PENS: dict[tuple[int, float], QPen] = {}
_NODE_BRUSH = pg.mkBrush(NODE_FILL)


def _ring_pen(color: QColor, width: float) -> QPen:
    """One pen object per ring style: pyqtgraph's symbol atlas caches rendered symbols by
    the pen object, so new pens on every redraw would render each ring again."""
    key = (color.rgba(), width)
    if key not in _PENS:
        _PENS[key] = pg.mkPen(color, width=width)
    return _PENS[key]


class GraphView(pg.GraphicsLayoutWidget):
    """A zoomable, pannable picture of the snapshot graph."""

    node_clicked = Signal(str)
    node_menu_requested = Signal(str, QPoint)
    drawn = Signal()

    def __init__(self, parent: QWidget | None = None, *, node_size: int = 56) -> None:
        super().__init__(parent)
        self.node_size = node_size
        self.setBackground(self.palette().base().color())
        self.viewbox = self.addViewBox()
        self.viewbox.setAspectLocked(True)
        self.viewbox.setMenuEnabled(False)
        self.scene_data: GraphScene | None = None
        self._gap = 0.0
        self._respread = QTimer(self)
        self._respread.setSingleShot(True)
        self._respread.setInterval(0)
        self._respread.timeout.connect(lambda: self.show_graph(self.scene_data))
        self._nodes_due: tuple[GraphScene, np.ndarray] | None = None
        self._nodes_timer = QTimer(self)
        self._nodes_timer.setSingleShot(True)
        self._nodes_timer.setInterval(0)
        self._nodes_timer.timeout.connect(self._draw_due_nodes)
        self.node_items: dict[str, QGraphicsPixmapItem] = {}
        self.path_points = np.zeros((0, 2))
        self._rings = pg.ScatterPlotItem(pxMode=True, hoverable=True, tip=self._tip)
        self._rings.sigClicked.connect(self._on_rings_clicked)
        self._placeholder = pg.TextItem("", color=EDGE_COLOR, anchor=(0.5, 0.5))

    @property
    def is_drawn(self) -> bool:
        """Whether the last ``show_graph`` is drawn in full (its nodes come a turn later)."""
        return self._nodes_due is None

    def show_graph(self, scene: GraphScene | None, message: str = "") -> None:
        """Redraw from ``scene``; with None, show ``message`` instead of a graph.

        The edges and the cycle are drawn now, the nodes at the next turn of the event
        loop (``drawn`` then fires), so no single turn blocks the window for the whole scene.
        """
        self._respread.stop()
        self._nodes_due = None
        self.viewbox.clear()
        self.node_items = {}
        self.path_points = np.zeros((0, 2))
        self.scene_data = scene
        if scene is None or not scene.ids:
            self._placeholder.setText(message)
            self.viewbox.addItem(self._placeholder)
            self._placeholder.setPos(0, 0)
            self.viewbox.setRange(xRange=(-1, 1), yRange=(-1, 1))
            self.drawn.emit()
            return
        self._gap = self._node_gap()
        xy = separate_nodes(self._normalised(scene.positions), min_gap=self._gap)
        self._draw_edges(scene, xy)
        self._draw_cycle(scene, xy)
        self.frame_all()
        self._nodes_due = (scene, xy)
        self._nodes_timer.start()

    def _draw_due_nodes(self) -> None:
        if self._nodes_due is not None:
            scene, xy = self._nodes_due
            self._nodes_due = None
            self._draw_nodes(scene, xy)
            self.drawn.emit()

    def frame_all(self) -> None:
        """Show the whole graph (the layout is normalised to [-1, 1]; nodes need a margin)."""
        margin = 1.0 + 1.2 * self.node_size / max(min(self.width(), self.height()), 200)
        self.viewbox.setRange(xRange=(-margin, margin), yRange=(-margin, margin), padding=0)

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        if getattr(self, "scene_data", None) is not None:  # pyqtgraph calls this in __init__
            if abs(self._node_gap() - self._gap) > 0.1 * self._gap:
                self._respread.start()  # spread the nodes for the new size, once resizing stops
            self.frame_all()

    def _node_gap(self) -> float:
        """A node's diameter (plus a little air) in layout units at the current size."""
        margin = 1.0 + 1.2 * self.node_size / max(min(self.width(), self.height()), 200)
        pixels_per_unit = max(min(self.width(), self.height()), 200) / (2 * margin)
        return 1.1 * self.node_size / pixels_per_unit

    def node_scene_pos(self, snapshot_id: str) -> QPointF:
        """Where a node's centre is, in the coordinates of the QGraphicsScene."""
        item = self.node_items[snapshot_id]
        return item.mapToScene(item.boundingRect().center())

    @staticmethod
    def _normalised(positions: np.ndarray) -> np.ndarray:
        xy = np.asarray(positions, float)[:, :2]
        span = float(np.abs(xy).max()) if xy.size else 0.0
        return xy / span if span > 0 else xy

    def _draw_edges(self, scene: GraphScene, xy: np.ndarray) -> None:
        pairs = edge_pairs(scene.distances)
        if not pairs:
            return
        d = np.array([scene.distances[i, j] for i, j in pairs])
        lo, hi = float(d.min()), float(d.max())
        closeness = 1.0 - (d - lo) / (hi - lo) if hi > lo else np.ones_like(d)
        levels = np.minimum((closeness * SHADE_LEVELS).astype(int), SHADE_LEVELS - 1)
        for level in range(SHADE_LEVELS):
            chosen = [pairs[k] for k in np.flatnonzero(levels == level)]
            if not chosen:
                continue
            color = QColor(EDGE_COLOR)
            color.setAlpha(int(30 + 170 * (level + 1) / SHADE_LEVELS))
            points = np.array([xy[i] for pair in chosen for i in pair])
            curve = pg.PlotCurveItem(
                points[:, 0],
                points[:, 1],
                connect="pairs",
                pen=pg.mkPen(color, width=1 + level / 2),
            )
            curve.setZValue(0)
            self.viewbox.addItem(curve)

    def _draw_cycle(self, scene: GraphScene, xy: np.ndarray) -> None:
        index = {s: i for i, s in enumerate(scene.ids)}
        steps = [index[s] for s in scene.order if s in index]
        if len(steps) < 2:
            return
        if scene.closed:
            steps.append(steps[0])
        points = xy[steps]
        self.path_points = points
        halo = pg.PlotCurveItem(
            points[:, 0], points[:, 1], pen=pg.mkPen(QColor(20, 22, 26, 200), width=7)
        )
        line = pg.PlotCurveItem(points[:, 0], points[:, 1], pen=pg.mkPen(CYCLE_COLOR, width=3.5))
        for z, item in enumerate((halo, line), start=1):
            item.setZValue(z)
            self.viewbox.addItem(item)
        for a, b in zip(points[:-1], points[1:], strict=True):
            dx, dy = b - a
            if math.hypot(dx, dy) < 1e-9:
                continue
            arrow = pg.ArrowItem(
                pos=tuple((a + b) / 2),
                angle=math.degrees(math.atan2(dy, -dx)),
                headLen=13,
                tailLen=None,
                pen=pg.mkPen(CYCLE_COLOR),
                brush=pg.mkBrush(CYCLE_COLOR),
            )
            arrow.setZValue(3)
            self.viewbox.addItem(arrow)

    def _draw_nodes(self, scene: GraphScene, xy: np.ndarray) -> None:
        rank = {s: k + 1 for k, s in enumerate(scene.order)}
        spots = []
        for i, snapshot_id in enumerate(scene.ids):
            spots.append(
                {
                    "pos": tuple(xy[i]),
                    "size": self.node_size + 10,
                    "pen": _ring_pen(*self._ring_style(scene, snapshot_id)),
                    "brush": _NODE_BRUSH,
                    "symbol": "s" if snapshot_id in scene.extremes else "o",
                    "data": snapshot_id,
                }
            )
            item = self._add_thumbnail(scene, snapshot_id, xy[i])
            if item is not None and snapshot_id in rank:
                self._add_badge(item, str(rank[snapshot_id]))
        self._rings.setData(spots)
        self._rings.setZValue(4)
        self.viewbox.addItem(self._rings)

    @staticmethod
    def _ring_style(scene: GraphScene, snapshot_id: str) -> tuple[QColor, float]:
        if snapshot_id in scene.extremes:
            return EXTREME_COLOR, 3.5
        if snapshot_id in scene.outliers:
            return OUTLIER_COLOR, 3.0
        if snapshot_id in scene.excluded:
            return EXCLUDED_COLOR, 1.5
        if snapshot_id in scene.order:
            return CYCLE_COLOR, 2.5
        return EXCLUDED_COLOR, 1.5

    def _add_thumbnail(
        self, scene: GraphScene, snapshot_id: str, at: np.ndarray
    ) -> QGraphicsPixmapItem | None:
        pixmap = scene.thumbnails.get(snapshot_id, QPixmap())
        if pixmap.isNull():
            return None
        pixmap = pixmap.scaled(
            self.node_size,
            self.node_size,
            Qt.AspectRatioMode.KeepAspectRatio,
            Qt.TransformationMode.SmoothTransformation,
        )
        item = QGraphicsPixmapItem(pixmap)
        item.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
        item.setOffset(-pixmap.width() / 2, -pixmap.height() / 2)
        item.setAcceptedMouseButtons(Qt.MouseButton.NoButton)
        if snapshot_id in scene.excluded or snapshot_id in scene.outliers:
            item.setOpacity(0.45)
        item.setPos(float(at[0]), float(at[1]))
        item.setZValue(5)
        item.setToolTip(self._tip(data=snapshot_id))
        self.viewbox.addItem(item)
        self.node_items[snapshot_id] = item
        return item

    def _add_badge(self, parent: QGraphicsItem, text: str) -> None:
        """A round number badge at the node's top-right corner (in screen pixels)."""
        radius = 9
        badge = QGraphicsEllipseItem(-radius, -radius, 2 * radius, 2 * radius, parent)
        badge.setBrush(CYCLE_COLOR)
        badge.setPen(QPen(QColor("white"), 1.5))
        badge.setPos(self.node_size / 2, -self.node_size / 2)
        label = QGraphicsSimpleTextItem(text, badge)
        font = label.font()
        font.setPixelSize(11)
        font.setBold(True)
        label.setFont(font)
        label.setBrush(QColor("white"))
        box = label.boundingRect()
        label.setPos(-box.width() / 2, -box.height() / 2)

    def _tip(self, x: float = 0, y: float = 0, data: object = None) -> str:
        scene = self.scene_data
        if scene is None or data not in scene.ids:
            return ""
        snapshot_id = str(data)
        role = [
            text
            for text, members in (
                ("extreme", scene.extremes),
                ("outlier", scene.outliers),
                ("left out by hand", scene.excluded),
            )
            if snapshot_id in members
        ]
        name = scene.names.get(snapshot_id) or snapshot_id
        if snapshot_id in scene.order:
            role.insert(0, f"frame {scene.order.index(snapshot_id) + 1} of {len(scene.order)}")
        return f"{name}" + (f" — {', '.join(role)}" if role else "")

    def _on_rings_clicked(self, _item: object, points: Sequence[object], event: object) -> None:
        if not points:
            return
        snapshot_id = str(points[0].data())
        if event.button() == Qt.MouseButton.RightButton:
            self.node_menu_requested.emit(snapshot_id, event.screenPos().toPoint())
        else:
            self.node_clicked.emit(snapshot_id)
