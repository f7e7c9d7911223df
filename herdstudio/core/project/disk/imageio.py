"""Reading photos and masks, the one way every module does it.

Policy
------
- **Result**: ``load_image`` returns uint8 (H, W, 3) RGB, or (H, W, 4) RGBA when the file
  has an alpha channel or a transparency key (RGBA, LA, palette with transparency, PNG
  tRNS). Grayscale and 1-bit files become RGB; 16-bit files keep their high byte
  (``value >> 8``, exact for 8-bit data stored as 16-bit). CMYK/YCbCr are converted to
  RGB. Floating-point images are refused. Multi-frame files (GIF, TIFF) give frame 0.
- **Orientation**: the EXIF orientation tag is applied, so the array is upright as a
  photo viewer shows it; every size below is the upright size.
- **Big photos**: a photo of more than ``max_pixels`` (default ``DEFAULT_MAX_PIXELS`` =
  64 MP, above every common camera) is reduced by the smallest integer factor ``f``
  that brings it under the cap, to ``ceil(W/f) x ceil(H/f)`` pixels (box filter; JPEGs
  are decoded at reduced size directly, so a 96 MP JPEG never exists in memory at full
  size). The size depends only on the file and ``max_pixels``, so every module that loads
  the photo with the default cap sees the same pixel grid: bboxes, strokes and fits in
  a project are in the pixels of the *loaded* image. ``image_info`` reads the header only
  and reports the loaded size and ``factor`` (original = loaded * factor).
  A photo of more than ``HARD_MAX_PIXELS`` (150 MP, e.g. 15000 x 10000) is refused with
  an ``ImageError`` before any pixel is decoded; decoding peaks at about
  ``HARD_MAX_PIXELS`` x bytes per pixel for formats other than JPEG.
- **Errors**: a missing, unreadable, truncated or non-image file raises ``ImageError``
  naming the file. Pillow's ``DecompressionBombWarning`` is silenced inside this module
  because the caps above replace it; its ``DecompressionBombError`` becomes ``ImageError``.
- **Masks**: ``load_mask`` is never reduced (masks are snapshot-sized); ``save_mask``
  writes an 8-bit single-channel 0/255 PNG any tool can open.
"""

from __future__ import annotations

import math
import os
import struct
import warnings
import zlib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import ExifTags, Image

from herdstudio.core.errors import ImageError, MaskError
from herdstudio.core.project.disk.atomic import atomic_save_png
from herdstudio.core.project.disk.safefile import check_regular_file

DEFAULT_MAX_PIXELS = 64_000_000
"""Soft cap: larger photos are reduced by an integer factor on load."""

HARD_MAX_PIXELS = 150_000_000
"""Hard cap: larger photos are refused before decoding."""

READABLE_FORMATS = ("PNG", "JPEG", "TIFF", "BMP", "WEBP", "GIF", "PPM")
"""Pillow formats herdstudio opens (camera MPO files open as JPEG; no EPS, which would run
Ghostscript)."""

_DECODE_ERRORS = (
    OSError,
    SyntaxError,
    ValueError,
    EOFError,
    struct.error,
    zlib.error,
    Image.DecompressionBombError,
)

_TRANSPOSE = {
    2: Image.Transpose.FLIP_LEFT_RIGHT,
    3: Image.Transpose.ROTATE_180,
    4: Image.Transpose.FLIP_TOP_BOTTOM,
    5: Image.Transpose.TRANSPOSE,
    6: Image.Transpose.ROTATE_270,
    7: Image.Transpose.TRANSVERSE,
    8: Image.Transpose.ROTATE_90,
}
"""EXIF orientation -> the transpose that makes the image upright (as ImageOps.exif_transpose)."""


@dataclass(frozen=True, slots=True)
class ImageInfo:
    """What ``load_image`` will return for a file, read from its header only.

    ``width``/``height`` are the loaded (upright, possibly reduced) size; the full-size
    photo is ``original_width`` x ``original_height`` = loaded size * ``factor`` (up to the
    rounding of ``ceil``).

    Attributes
    ----------
    path : Path
        The file.
    width, height : int
        The loaded size, upright.
    original_width, original_height : int
        The file's own size, upright.
    factor : int
        The integer reduction (1 for none).
    orientation : int
        The EXIF orientation tag (1 when absent).
    has_alpha : bool
        Whether ``load_image`` returns RGBA.
    mode, format : str
        Pillow's mode and format names, for messages.
    """

    path: Path
    width: int
    height: int
    original_width: int
    original_height: int
    factor: int
    orientation: int
    has_alpha: bool
    mode: str
    format: str

    @property
    def scale(self) -> float:
        """Loaded pixels per original pixel (1.0, 0.5, 0.333...)."""
        return 1.0 / self.factor

    @property
    def shape(self) -> tuple[int, int, int]:
        """The shape of the array ``load_image`` returns."""
        return (self.height, self.width, 4 if self.has_alpha else 3)


def reduction_factor(width: int, height: int, max_pixels: int | None) -> int:
    """The smallest integer ``f`` with ``ceil(width/f) * ceil(height/f) <= max_pixels``.

    Parameters
    ----------
    width, height : int
        The full size.
    max_pixels : int or None
        The budget; None means no reduction.

    Returns
    -------
    int
        1 or more.

    Examples
    --------
    >>> reduction_factor(6000, 4000, 12_000_000)
    2
    """
    if max_pixels is None or width * height <= max_pixels:
        return 1
    if max_pixels < 1:
        raise ValueError(f"max_pixels must be positive, got {max_pixels}")
    factor = max(2, math.floor(math.sqrt(width * height / max_pixels)))
    while math.ceil(width / factor) * math.ceil(height / factor) > max_pixels:
        factor += 1
    return factor


@contextmanager
def _opened(path: Path) -> Iterator[Image.Image]:
    """Open an image lazily, turning every failure into an ``ImageError`` naming the file."""
    if not path.exists():
        raise ImageError(f"{path}: no such file")
    if path.is_dir():
        raise ImageError(f"{path}: is a folder, not an image")
    check_regular_file(path, what="image file", error=ImageError)  # a FIFO would block
    try:
        with warnings.catch_warnings():
            # Our own caps (checked right after opening) replace Pillow's bomb warning.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            image = Image.open(path, formats=READABLE_FORMATS)
    except Image.DecompressionBombError as error:
        limit = f"{HARD_MAX_PIXELS / 1e6:.0f} megapixels"
        message = f"{path}: image too large ({error}); herdstudio opens up to {limit}"
        raise ImageError(message) from None
    except Image.UnidentifiedImageError:
        names = ", ".join(READABLE_FORMATS)
        raise ImageError(f"{path}: not an image herdstudio can read ({names})") from None
    except _DECODE_ERRORS as error:
        raise ImageError(f"{path}: cannot read the image ({error})") from None
    with image:
        try:
            yield image
        except _DECODE_ERRORS as error:
            raise ImageError(f"{path}: damaged or truncated image ({error})") from None
        except MemoryError:
            w, h = image.size
            raise ImageError(f"{path}: not enough memory to load a {w}x{h} image") from None


def _orientation(image: Image.Image) -> int:
    """The EXIF orientation (1-8), read without decoding pixels; 1 when absent or invalid."""
    if image.format == "PNG" and "exif" not in image.info:
        return 1  # Pillow would decode the whole PNG to look for a late eXIf chunk
    try:
        value = image.getexif().get(ExifTags.Base.Orientation, 1)
    except _DECODE_ERRORS:
        return 1
    return value if value in _TRANSPOSE else 1


def _has_alpha(image: Image.Image) -> bool:
    return image.mode in ("RGBA", "LA", "PA", "RGBa", "La") or "transparency" in image.info


def _info(path: Path, image: Image.Image, max_pixels: int | None) -> ImageInfo:
    """Check the caps and compute the loaded size; raises ``ImageError`` above the hard cap."""
    width, height = image.size
    if width * height > HARD_MAX_PIXELS:
        raise ImageError(
            f"{path}: {width}x{height} is {width * height / 1e6:.0f} megapixels, more than "
            f"herdstudio opens ({HARD_MAX_PIXELS / 1e6:.0f} MP); downscale the photo first"
        )
    if image.mode == "F":
        raise ImageError(f"{path}: floating-point images are not supported; save as 8 or 16 bit")
    factor = reduction_factor(width, height, max_pixels)
    loaded = (math.ceil(width / factor), math.ceil(height / factor))
    orientation = _orientation(image)
    if orientation >= 5:  # rotated by 90 degrees: width and height swap
        width, height, loaded = height, width, loaded[::-1]
    return ImageInfo(
        path=path,
        width=loaded[0],
        height=loaded[1],
        original_width=width,
        original_height=height,
        factor=factor,
        orientation=orientation,
        has_alpha=_has_alpha(image),
        mode=image.mode,
        format=image.format or "",
    )


def image_info(
    path: str | os.PathLike[str], *, max_pixels: int | None = DEFAULT_MAX_PIXELS
) -> ImageInfo:
    """What ``load_image(path, max_pixels=...)`` returns, from the file header alone.

    Parameters
    ----------
    path, max_pixels
        As for ``load_image``.

    Returns
    -------
    ImageInfo

    Raises
    ------
    ImageError
        A missing, unreadable or too large file, naming it.
    """
    path = Path(path)
    with _opened(path) as image:
        return _info(path, image, max_pixels)


def _to_8bit(image: Image.Image) -> Image.Image:
    """16- and 32-bit integer gray to 8-bit gray by keeping the high byte."""
    if not image.mode.startswith("I"):
        return image
    values = np.asarray(image)
    return Image.fromarray((np.clip(values, 0, 65535) >> 8).astype(np.uint8), "L")


def _raw(info: ImageInfo) -> tuple[int, int]:
    """The stored (not upright) full size of the file."""
    if info.orientation >= 5:
        return (info.original_height, info.original_width)
    return (info.original_width, info.original_height)


def _decode(image: Image.Image, info: ImageInfo, mode: str) -> Image.Image:
    """Decode pixels in ``mode`` (8 bits per channel) at the loaded size, upright."""
    target = (info.width, info.height) if info.orientation < 5 else (info.height, info.width)
    if info.factor > 1 and image.format in ("JPEG", "MPO"):
        image.draft(image.mode, target)  # DCT scaling: decode at 1/2, 1/4 or 1/8 size
    image.load()
    decoded = _to_8bit(image)
    if decoded.mode != mode:
        decoded = decoded.convert(mode)  # before resizing: palettes only resize with NEAREST
    if info.factor > 1 and decoded.size == _raw(info):
        decoded = decoded.reduce(info.factor)  # one pass, no full-width intermediate image
    if decoded.size != target:
        decoded = decoded.resize(target, Image.Resampling.BOX)
    if info.orientation in _TRANSPOSE:
        decoded = decoded.transpose(_TRANSPOSE[info.orientation])
    return decoded


def load_image_with_info(
    path: str | os.PathLike[str], *, max_pixels: int | None = DEFAULT_MAX_PIXELS
) -> tuple[np.ndarray, ImageInfo]:
    """``load_image`` and the ``ImageInfo`` that maps its pixels back to the file's.

    Parameters
    ----------
    path, max_pixels
        As for ``load_image``.

    Returns
    -------
    image : (H, W, 3) or (H, W, 4) uint8 ndarray
        RGB or RGBA, upright.
    info : ImageInfo
    """
    path = Path(path)
    with _opened(path) as image:
        info = _info(path, image, max_pixels)
        decoded = _decode(image, info, "RGBA" if info.has_alpha else "RGB")
        if decoded is not image:
            image.close()  # frees the full-size pixels before the array copy
        array = np.asarray(decoded)
    if not array.flags.writeable:
        array = array.copy()
    return array, info


def load_image(
    path: str | os.PathLike[str], *, max_pixels: int | None = DEFAULT_MAX_PIXELS
) -> np.ndarray:
    """A photo as uint8 (H, W, 3) RGB or (H, W, 4) RGBA, upright, at most ``max_pixels``.

    See the module docstring for the policy; raises ``ImageError`` naming the file.
    ``max_pixels=None`` disables the reduction (the hard cap still applies).

    Parameters
    ----------
    path : str or os.PathLike
        A PNG, JPEG, TIFF, BMP, WebP, GIF or PPM file; EXIF orientation is applied.
    max_pixels : int or None
        Reduce by the smallest integer factor that fits (``reduction_factor``); None keeps
        the full size.

    Returns
    -------
    numpy.ndarray
        uint8 (H, W, 3) RGB, or (H, W, 4) RGBA when the file has alpha; row 0 is the top
        of the picture, column 0 its left (pixel (x, y) is ``image[y, x]``).

    Raises
    ------
    ImageError
        A missing, unreadable, truncated or too large file, naming it.
    """
    return load_image_with_info(path, max_pixels=max_pixels)[0]


def load_mask(path: str | os.PathLike[str], *, allow_empty: bool = False) -> np.ndarray:
    """A mask file as bool (H, W): alpha > 127 when the file has alpha, else gray > 127.

    Raises ``ImageError`` for an unreadable file and ``MaskError`` for an empty mask
    (unless ``allow_empty``: a project keeps a snapshot whose mask was erased).

    Parameters
    ----------
    path : str or os.PathLike
        An image file; its alpha channel if it has one, else its gray level.
    allow_empty : bool
        Accept a mask with no True pixel.

    Returns
    -------
    numpy.ndarray
        bool (H, W), True where the animal is; ``mask[y, x]`` for pixel (x, y).

    Raises
    ------
    ImageError
        The file cannot be read.
    MaskError
        The mask is empty and ``allow_empty`` is False.
    """
    path = Path(path)
    with _opened(path) as image:
        info = _info(path, image, None)
        decoded = _decode(image, info, "RGBA" if info.has_alpha else "L")
        channel = decoded.getchannel("A") if info.has_alpha else decoded
        mask = np.asarray(channel) > 127
    if not allow_empty and not mask.any():
        raise MaskError(f"{path}: the mask is empty (no pixel above 127)")
    return mask


def save_mask(path: str | os.PathLike[str], mask: np.ndarray, *, sync_folder: bool = True) -> None:
    """Write a bool (H, W) mask as an 8-bit single-channel 0/255 PNG, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The PNG file.
    mask : (H, W) bool ndarray
        True where the animal is.
    sync_folder : bool
        As in ``atomic.atomic_write_bytes``.
    """
    mask = np.asarray(mask)
    if mask.dtype != bool or mask.ndim != 2:
        raise MaskError(
            f"{path}: a mask must be a 2-D bool array, got {mask.dtype} of shape {mask.shape}"
        )
    if 0 in mask.shape:
        raise MaskError(f"{path}: cannot save an empty mask of shape {mask.shape}")
    atomic_save_png(path, mask.astype(np.uint8) * 255, sync_folder=sync_folder)
