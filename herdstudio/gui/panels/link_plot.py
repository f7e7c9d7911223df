"""The link between two views' cycles as a plot: the cost of every cyclic shift, both ways.

Bars side by side per shift: playing the second view forwards (blue) and backwards
(violet); the chosen shift is orange. A clear minimum means the two cycles lock in step;
another bar almost as low (the link's confidence is small) means the link is a guess, and
the plot says so in its title. Clicking a bar picks that shift and direction by hand
(``linking_cost.pick_shift``, through the page that owns the plot). The numbers come from
``Link.costs_forward`` and ``Link.costs_reversed`` (projects saved before those existed:
``Link.costs`` alone).
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QWidget

from herdstudio.core.project.model import Link

FORWARD_COLOR = QColor(90, 150, 230)
REVERSED_COLOR = QColor(160, 110, 210)
CHOSEN_COLOR = QColor(236, 152, 28)
WARNING_COLOR = "#d04a2a"
METHOD_TEXT = {"shared": "what both views see", "report": "Eq. 8 (quaternions)"}


class LinkPlot(pg.PlotWidget):
    """Bars of the link cost per shift in both directions, the chosen one highlighted.

    Clicking a bar emits ``shift_picked(shift, reversed)``: the user's own choice where the
    link is ambiguous.
    """

    shift_picked = Signal(int, bool)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setBackground(self.palette().base().color())
        self.setMenuEnabled(False)
        self.setLabel("bottom", "shift (frames)")
        self.setLabel("left", "cost")
        self.showGrid(x=False, y=True, alpha=0.2)
        self.setMouseEnabled(x=False, y=False)
        self.bars: pg.BarGraphItem | None = None  # the chosen direction's costs
        self.other_bars: pg.BarGraphItem | None = None
        self.warning = ""
        self.link: Link | None = None
        self.setMinimumHeight(150)
        self.scene().sigMouseClicked.connect(self._on_click)

    def show_link(self, link: Link | None) -> None:
        """Plot both directions' costs of ``link`` (or clear the plot)."""
        self.clear()
        self.bars = self.other_bars = None
        self.warning = ""
        self.link = link
        if link is None or not link.costs:
            self.setTitle("Link the two views to see the cost of each shift")
            return
        chosen = np.asarray(link.costs, float)
        other = np.asarray(link.costs_forward if link.reversed else link.costs_reversed, float)
        both = len(other) == len(chosen)
        shifts = np.arange(len(chosen))
        width, offset = (0.4, 0.2) if both else (0.8, 0.0)
        if both:
            self.addLegend(offset=(-4, 2), colCount=2)
        own = REVERSED_COLOR if link.reversed else FORWARD_COLOR
        brushes = [pg.mkBrush(CHOSEN_COLOR if s == link.shift else own) for s in shifts]
        self.bars = pg.BarGraphItem(
            x=shifts + (offset if link.reversed else -offset),
            height=chosen,
            width=width,
            brushes=brushes,
            brush=pg.mkBrush(own),
            name="backwards" if link.reversed else "forwards",
        )
        self.addItem(self.bars)
        if both:
            self.other_bars = pg.BarGraphItem(
                x=shifts + (-offset if link.reversed else offset),
                height=other,
                width=width,
                brush=pg.mkBrush(FORWARD_COLOR if link.reversed else REVERSED_COLOR),
                name="forwards" if link.reversed else "backwards",
            )
            self.addItem(self.other_bars)
        self.setXRange(-0.6, len(chosen) - 0.4, padding=0)
        self.setYRange(0, float(max(chosen.max(), other.max() if both else 0.0)) * 1.3)
        self.setTitle(self._title(link, chosen), size="9pt")
        hint = "Click a bar to use that shift and direction instead."
        views = f"{link.views[0]} ↔ {link.views[1]}: "
        self.setToolTip(views + (f"{self.warning}. " if self.warning else "") + hint)
        step = max(1, len(chosen) // 12)
        self.getAxis("bottom").setTicks([[(s, str(s)) for s in shifts[::step]]])

    def bar_at(self, x: float) -> tuple[int, bool] | None:
        """The (shift, reversed) of the bar at view x (forwards left, backwards right)."""
        link = self.link
        if link is None or not link.costs:
            return None
        shift = int(round(x))
        if not 0 <= shift < len(link.costs) or abs(x - shift) > 0.45:
            return None
        both = self.other_bars is not None
        return shift, (x > shift) if both else link.reversed

    def _on_click(self, event) -> None:
        if event.button() != Qt.MouseButton.LeftButton or self.link is None:
            return
        view = self.plotItem.vb
        if not view.sceneBoundingRect().contains(event.scenePos()):
            return
        picked = self.bar_at(view.mapSceneToView(event.scenePos()).x())
        if picked is not None and picked != (self.link.shift, self.link.reversed):
            self.shift_picked.emit(*picked)

    def _title(self, link: Link, chosen: np.ndarray) -> str:
        """Short lines (the plot sits in a narrow panel): the choice, its grounds, a warning."""
        direction = "backwards" if link.reversed else "forwards"
        text = f"shift {link.shift} {direction}, cost {chosen[link.shift]:.3g}"
        method = METHOD_TEXT.get(link.method, link.method)
        if link.confidence is None:
            details = f"{method}, by hand" if link.costs_forward else method
        else:
            details = f"{method}, confidence {link.confidence:.2f}"
        if link.ambiguous:
            self.warning = "Ambiguous: another shift or direction fits almost as well"
            details += f"<br><span style='color:{WARNING_COLOR}'>⚠ ambiguous link</span>"
        return f"{text}<br><small>{details}</small>"
