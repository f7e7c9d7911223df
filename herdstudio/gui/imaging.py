"""ndarray -> QImage/QPixmap conversion (always copying) and mask-overlay colouring.

Every image shown by the GUI goes through ``to_qimage``: the QImage owns its pixels, so
a numpy buffer freed or changed later can never corrupt what is on screen.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtGui import QColor, QImage, QPixmap

OVERLAY_COLOR = QColor(64, 160, 255)
"""The default colour of a cut proposal drawn over the photo."""


def to_qimage(array: np.ndarray) -> QImage:
    """A QImage holding a copy of a uint8 gray (H, W), RGB (H, W, 3) or RGBA (H, W, 4) array.

    A bool array is shown as black/white.
    """
    array = np.asarray(array)
    if array.dtype == bool:
        array = array.astype(np.uint8) * 255
    if array.dtype != np.uint8:
        raise ValueError(f"expected a uint8 or bool image, got {array.dtype}")
    if array.ndim == 2:
        fmt, channels = QImage.Format.Format_Grayscale8, 1
    elif array.ndim == 3 and array.shape[2] == 3:
        fmt, channels = QImage.Format.Format_RGB888, 3
    elif array.ndim == 3 and array.shape[2] == 4:
        fmt, channels = QImage.Format.Format_RGBA8888, 4
    else:
        raise ValueError(f"expected an (H, W), (H, W, 3) or (H, W, 4) image, got {array.shape}")
    array = np.ascontiguousarray(array)
    height, width = array.shape[:2]
    image = QImage(array.data, width, height, width * channels, fmt)
    return image.copy()


def to_qpixmap(array: np.ndarray) -> QPixmap:
    """A QPixmap of a copy of ``array`` (see ``to_qimage``)."""
    return QPixmap.fromImage(to_qimage(array))


def display_image(array: np.ndarray) -> QImage:
    """A photo (uint8 RGB or RGBA) as a QImage that owns its pixels, already in the
    format the screen draws (32 bits per pixel), so ``QPixmap.fromImage`` on the GUI
    thread shares it instead of converting. Made for a worker thread: the pixels are
    written by numpy, which lets the GUI thread run meanwhile (Qt's own copy and
    conversion of a 24 MP photo hold Python's lock for a few hundred ms)."""
    array = np.asarray(array)
    height, width = array.shape[:2]
    alpha = array.ndim == 3 and array.shape[2] == 4
    if array.ndim != 3 or array.shape[2] not in (3, 4) or array.dtype != np.uint8:
        return to_qimage(array)
    fmt = QImage.Format.Format_ARGB32 if alpha else QImage.Format.Format_RGB32
    image = QImage(width, height, fmt)
    pixels = np.frombuffer(image.bits(), np.uint8).reshape(height, image.bytesPerLine())
    bgra = pixels[:, : 4 * width].reshape(height, width, 4)
    for channel, source in ((0, 2), (1, 1), (2, 0)):  # 0xAARRGGBB: B, G, R, A in memory
        bgra[..., channel] = array[..., source]
    bgra[..., 3] = array[..., 3] if alpha else 255
    return image


def mask_overlay(
    mask: np.ndarray, color: QColor = OVERLAY_COLOR, *, alpha: int = 110, outline: bool = True
) -> np.ndarray:
    """An RGBA (H, W, 4) uint8 layer that tints ``mask`` in ``color`` with a solid outline.

    The outline (the mask's boundary pixels, fully opaque) keeps a thin or pale animal
    visible against any photo.
    """
    mask = np.asarray(mask, dtype=bool)
    layer = np.zeros((*mask.shape, 4), np.uint8)
    layer[mask] = (color.red(), color.green(), color.blue(), alpha)
    if outline and mask.any():
        edge = mask_edge(mask)
        layer[edge] = (color.red(), color.green(), color.blue(), 255)
    return layer


def mask_edge(mask: np.ndarray) -> np.ndarray:
    """Pixels of ``mask`` with a 4-neighbour outside it (the one-pixel inner boundary)."""
    padded = np.pad(mask, 1, constant_values=False)
    interior = padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:] & mask
    return mask & ~interior


def cutout_rgba(image: np.ndarray, mask: np.ndarray, bbox: tuple[int, int, int, int]) -> np.ndarray:
    """The animal as an RGBA crop: the photo's pixels inside ``bbox``, transparent off-mask."""
    x, y, w, h = bbox
    crop = np.asarray(image)[y : y + h, x : x + w]
    out = np.zeros((h, w, 4), np.uint8)
    ch, cw = crop.shape[:2]
    out[:ch, :cw, :3] = crop[..., :3]
    alpha = np.asarray(mask, bool)[:ch, :cw]
    if crop.shape[2] == 4:
        alpha = alpha & (crop[..., 3] > 0)
    out[:ch, :cw, 3] = np.where(alpha, 255, 0)
    return out
