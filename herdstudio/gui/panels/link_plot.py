"""The link between two views' cycles as a plot: the cost of every cyclic shift (Eq. 7).

The chosen shift (the minimum) is marked; a clear minimum means the two cycles lock
in step, a flat curve that the link is a guess. The numbers come from ``Link.costs``.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QWidget

from herdstudio.core.project.model import Link

BAR_COLOR = QColor(90, 150, 230)
CHOSEN_COLOR = QColor(236, 152, 28)


class LinkPlot(pg.PlotWidget):
    """Bars of the link cost per shift, the chosen shift highlighted."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setBackground(self.palette().base().color())
        self.setMenuEnabled(False)
        self.setLabel("bottom", "shift (frames)")
        self.setLabel("left", "cost")
        self.showGrid(x=False, y=True, alpha=0.2)
        self.setMouseEnabled(x=False, y=False)
        self.bars: pg.BarGraphItem | None = None
        self.setMinimumHeight(150)

    def show_link(self, link: Link | None) -> None:
        """Plot ``link.costs`` (or clear the plot)."""
        self.clear()
        self.bars = None
        if link is None or not link.costs:
            self.setTitle("Link the two views to see the cost of each shift")
            return
        costs = np.asarray(link.costs, float)
        shifts = np.arange(len(costs))
        brushes = [pg.mkBrush(CHOSEN_COLOR if s == link.shift else BAR_COLOR) for s in shifts]
        self.bars = pg.BarGraphItem(x=shifts, height=costs, width=0.8, brushes=brushes)
        self.addItem(self.bars)
        direction = "reversed" if link.reversed else "same direction"
        self.setTitle(
            f"{link.views[0]} ↔ {link.views[1]}: shift {link.shift} ({direction}),"
            f" cost {costs[link.shift]:.3g}"
        )
