import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QColor
from PySide6.QtTest import QTest

from herdstudio.gui.canvas import ImageCanvas
from herdstudio.gui.imaging import mask_edge, mask_overlay, to_qimage


class RecordingTool:
    def __init__(self):
        self.events = []

    def press(self, pos, event):
        self.events.append(("press", pos.x(), pos.y()))

    def move(self, pos, event):
        self.events.append(("move", pos.x(), pos.y()))

    def release(self, pos, event):
        self.events.append(("release", pos.x(), pos.y()))

    def cursor_radius(self):
        return 12.0


@pytest.fixture
def canvas(qtbot):
    canvas = ImageCanvas()
    qtbot.addWidget(canvas)
    canvas.resize(400, 300)
    image = np.zeros((200, 300, 3), np.uint8)
    image[:, :, 1] = np.arange(300, dtype=np.uint8)[None, :]
    canvas.set_image(image)
    canvas.show()
    qtbot.waitExposed(canvas)
    canvas.set_zoom(1.0)
    return canvas


def test_to_qimage_copies_the_pixels():
    array = np.zeros((3, 4, 3), np.uint8)
    array[1, 2] = (10, 20, 30)
    image = to_qimage(array)
    array[1, 2] = (255, 255, 255)  # the QImage must not see later changes
    assert (image.width(), image.height()) == (4, 3)
    assert QColor(image.pixel(2, 1)).getRgb()[:3] == (10, 20, 30)


def test_to_qimage_rejects_float_images():
    with pytest.raises(ValueError, match="uint8"):
        to_qimage(np.zeros((2, 2), np.float32))


def test_mask_overlay_tints_inside_and_outlines_the_edge():
    mask = np.zeros((7, 7), bool)
    mask[1:6, 1:6] = True
    layer = mask_overlay(mask, QColor(0, 0, 255), alpha=100)
    assert layer[3, 3, 3] == 100 and layer[1, 3, 3] == 255 and layer[0, 0, 3] == 0
    assert mask_edge(mask).sum() == 16


def test_scene_coordinates_are_image_pixels(canvas):
    view_point = canvas.mapFromScene(QPointF(120.0, 80.0))
    assert canvas.mapToScene(view_point).toPoint() == QPoint(120, 80)
    assert canvas.image_size() == (300, 200)


def test_wheel_zooms_at_the_cursor(canvas, qtbot):
    canvas.set_zoom(2.0)
    anchor = canvas.mapFromScene(QPointF(150, 100))
    before = canvas.mapToScene(anchor)
    from PySide6.QtGui import QWheelEvent

    event = QWheelEvent(
        QPointF(anchor),
        QPointF(canvas.viewport().mapToGlobal(anchor)),
        QPoint(0, 0),
        QPoint(0, 120),
        Qt.MouseButton.NoButton,
        Qt.KeyboardModifier.NoModifier,
        Qt.ScrollPhase.NoScrollPhase,
        False,
    )
    canvas.wheelEvent(event)
    assert canvas.zoom() == pytest.approx(2.5)
    after = canvas.mapToScene(anchor)
    assert abs(after.x() - before.x()) < 1.5 and abs(after.y() - before.y()) < 1.5


def test_fit_to_window_shows_the_whole_photo(canvas):
    canvas.set_zoom(8.0)
    canvas.fit_to_window()
    visible = canvas.mapToScene(canvas.viewport().rect()).boundingRect()
    assert visible.contains(QPointF(0.5, 0.5)) and visible.contains(QPointF(299.5, 199.5))


def test_middle_drag_pans_and_does_not_reach_the_tool(canvas, qtbot):
    tool = RecordingTool()
    canvas.tool = tool
    canvas.set_zoom(4.0)
    viewport = canvas.viewport()
    start = canvas.mapToScene(viewport.rect().center())
    QTest.mousePress(viewport, Qt.MouseButton.MiddleButton, pos=QPoint(200, 150))
    QTest.mouseMove(viewport, QPoint(150, 120))
    QTest.mouseRelease(viewport, Qt.MouseButton.MiddleButton, pos=QPoint(150, 120))
    moved = canvas.mapToScene(viewport.rect().center())
    assert moved.x() > start.x() + 5 and moved.y() > start.y() + 3
    assert not [e for e in tool.events if e[0] == "press"]


def test_space_drag_pans(canvas, qtbot):
    canvas.set_zoom(4.0)
    viewport = canvas.viewport()
    start = canvas.mapToScene(viewport.rect().center())
    QTest.keyPress(canvas, Qt.Key.Key_Space)
    QTest.mousePress(viewport, Qt.MouseButton.LeftButton, pos=QPoint(200, 150))
    QTest.mouseMove(viewport, QPoint(240, 150))
    QTest.mouseRelease(viewport, Qt.MouseButton.LeftButton, pos=QPoint(240, 150))
    QTest.keyRelease(canvas, Qt.Key.Key_Space)
    assert canvas.mapToScene(viewport.rect().center()).x() < start.x() - 5


def test_left_drag_goes_to_the_tool_in_image_pixels(canvas, qtbot):
    tool = RecordingTool()
    canvas.tool = tool
    viewport = canvas.viewport()
    a, b = canvas.mapFromScene(QPointF(20, 30)), canvas.mapFromScene(QPointF(90, 60))
    QTest.mousePress(viewport, Qt.MouseButton.LeftButton, pos=a)
    QTest.mouseMove(viewport, b)
    QTest.mouseRelease(viewport, Qt.MouseButton.LeftButton, pos=b)
    kinds = [e[0] for e in tool.events]
    assert kinds[0] == "press" and kinds[-1] == "release" and "move" in kinds
    assert tool.events[0][1:] == pytest.approx((20, 30), abs=1)
    assert tool.events[-1][1:] == pytest.approx((90, 60), abs=1)
    cursor = canvas.size_cursor()
    assert cursor.isVisible() and cursor.rect().width() == pytest.approx(24.0)
