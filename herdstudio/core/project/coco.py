"""Reading COCO instance masks of one photo, bounded: every value checked before it is decoded.

The file goes through ``safefile`` (a regular file, at most 64 MB, nested at most 64
deep). Every polygon and RLE is validated against the photo before pycocotools sees it:
finite numbers (no booleans, no strings), polygon points within half the photo's size of
it, at most ``MAX_POLYGONS`` polygons and ``MAX_POINTS`` points per instance, an RLE whose
size is the photo's and whose counts sum to height x width. So memory is bounded by the
photo's size, never by what an annotation claims, and a malformed entry is a one-line
``MaskError`` naming it.
"""

from __future__ import annotations

import contextlib
import math
import os
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from herdstudio.core.errors import MaskError
from herdstudio.core.project.disk.safefile import load_json_file

MAX_INSTANCES = 2000
"""Most instances imported from one image at once."""
MAX_PHOTOS_OF_MASKS = 50
"""The instances' boxes may cover at most this many times the photo's area in all (so the
masks held in memory are bounded by the photo's size, whatever the file claims)."""
MAX_POLYGONS = 1000
"""Most polygons in one instance's segmentation."""
MAX_POINTS = 100_000
"""Most polygon points in one instance (all its polygons)."""
MARGIN = 0.5
"""Polygon points may lie this fraction of the photo's width/height outside it."""

Box = tuple[int, int, int, int]


@contextlib.contextmanager
def quiet_pycocotools() -> Iterator[None]:
    """pycocotools' decoder warns about NumPy 2's ``copy`` keyword; the masks are right.

    Yields
    ------
    None
        Inside the block that warning is silenced.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "__array__ implementation", DeprecationWarning)
        yield


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def read_coco(path: str | os.PathLike[str]) -> dict[str, Any]:
    """A COCO instances document (bounded read), with ``images`` and ``annotations`` lists.

    Parameters
    ----------
    path : str or os.PathLike
        The COCO JSON file.

    Returns
    -------
    dict
        The document.

    Raises
    ------
    MaskError
        Not a regular file, too large or deep, not JSON, or without the two lists.
    """
    data = load_json_file(path, what="COCO file", error=MaskError)
    if not isinstance(data, dict) or not all(
        isinstance(data.get(k), list) for k in ("images", "annotations")
    ):
        raise MaskError(f"{path}: not a COCO instances file (needs images and annotations)")
    if not isinstance(data.get("categories", []), list):
        raise MaskError(f"{path}: categories must be a list")
    return data


def find_image(
    data: dict[str, Any], path: Path, image_id: int | None, photo: Path
) -> dict[str, Any]:
    """The image entry with ``image_id``, else the one whose file name is the photo's.

    Parameters
    ----------
    data : dict
        The COCO document.
    path : Path
        Its file, for messages.
    image_id : int or None
        The ``--image-id`` given, if any.
    photo : Path
        The view's photo.

    Returns
    -------
    dict
        The ``images`` entry.

    Raises
    ------
    MaskError
        When no entry matches.
    """
    images = [e for e in data["images"] if isinstance(e, dict) and _is_int(e.get("id"))]
    for entry in images:
        if image_id is not None and entry["id"] == image_id:
            return entry
        name = entry.get("file_name")
        if image_id is None and isinstance(name, str) and Path(name).name == photo.name:
            return entry
    if image_id is not None:
        raise MaskError(f"{path}: no image with id {image_id}")
    raise MaskError(f"{path}: no image named {photo.name} (the view's photo); give --image-id N")


def check_image_size(image: dict[str, Any], path: Path, size: tuple[int, int], view: str) -> None:
    """The image entry's width and height must be whole numbers equal to the photo's.

    Parameters
    ----------
    image : dict
        The ``images`` entry.
    path : Path
        The COCO file, for messages.
    size : (int, int)
        The photo's (width, height).
    view : str
        The view's id, for messages.

    Raises
    ------
    MaskError
        For a missing, non-integer or different size.
    """
    width, height = size
    for key in ("width", "height"):
        if not _is_int(image.get(key)):
            raise MaskError(
                f"{path}: image {image['id']} has {key} {image.get(key)!r}, not a whole number "
                "of pixels"
            )
    if (image["width"], image["height"]) != (width, height):
        raise MaskError(
            f"{path}: image {image['id']} is {image['width']}x{image['height']} but the photo "
            f"of view {view} is {width}x{height}"
        )


def categories(data: dict[str, Any]) -> dict[int, str]:
    """Category id -> name (entries without a whole-number id are left out).

    Parameters
    ----------
    data : dict
        The COCO document.

    Returns
    -------
    dict of int to str
    """
    found = {}
    for entry in data.get("categories", []):
        if isinstance(entry, dict) and _is_int(entry.get("id")):
            found[entry["id"]] = str(entry.get("name", ""))
    return found


def category_ids(data: dict[str, Any], path: Path, category: str | None) -> set[int] | None:
    """The ids ``--category NAME|ID`` selects.

    Parameters
    ----------
    data : dict
        The COCO document.
    path : Path
        Its file, for messages.
    category : str or None
        A category name or id; None selects all.

    Returns
    -------
    set of int or None
        None for all categories.

    Raises
    ------
    MaskError
        Listing the document's category names, when none matches.
    """
    if category is None:
        return None
    names = categories(data)
    ids = {i for i, name in names.items() if name == category}
    if category.isdigit() and int(category) in names:
        ids.add(int(category))
    if not ids:
        listed = ", ".join(sorted(names.values())) or "none"
        raise MaskError(f"{path}: no category {category!r} (categories: {listed})")
    return ids


def instance_masks(
    data: dict[str, Any], path: Path, image: dict[str, Any], wanted: set[int] | None
) -> list[tuple[np.ndarray, Box, str]]:
    """Every (matching) instance of ``image`` as (mask cropped to its box, box, name).

    Memory is bounded by the photo's size: at most ``MAX_INSTANCES`` instances, covering at
    most ``MAX_PHOTOS_OF_MASKS`` times the photo's area, whatever the annotations claim.

    Parameters
    ----------
    data : dict
        The COCO document.
    path : Path
        Its file, for messages.
    image : dict
        The ``images`` entry, its size already checked.
    wanted : set of int or None
        The category ids to import; None for all.

    Returns
    -------
    list of ((h, w) bool ndarray, (x, y, w, h), str)
        Each non-empty instance's cropped mask, its box in the photo, and "CATEGORY ID".
    """
    width, height = image["width"], image["height"]
    names = categories(data)
    found = []
    budget = MAX_PHOTOS_OF_MASKS * width * height
    for ann in data["annotations"]:
        if not isinstance(ann, dict) or ann.get("image_id") != image["id"]:
            continue
        category = ann.get("category_id")
        if wanted is not None and (not _is_int(category) or category not in wanted):
            continue
        if len(found) >= MAX_INSTANCES:
            raise MaskError(f"{path}: over {MAX_INSTANCES} instances in image {image['id']}")
        where = f"{path}: annotation {ann.get('id')!r}"
        mask = annotation_mask(ann.get("segmentation"), width, height, where)
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        if rows.size:
            y, x = int(rows[0]), int(cols[0])
            h, w = int(rows[-1]) + 1 - y, int(cols[-1]) + 1 - x
            label = names.get(category, "") if _is_int(category) else ""
            name = f"{label} {ann.get('id')}".strip()
            found.append((mask[y : y + h, x : x + w].copy(), (x, y, w, h), name))
            budget -= w * h
            if budget < 0:
                raise MaskError(
                    f"{path}: the instances of image {image['id']} cover over "
                    f"{MAX_PHOTOS_OF_MASKS} times the photo's area; import fewer at once"
                )
    return found


def annotation_mask(segmentation: Any, width: int, height: int, where: str) -> np.ndarray:
    """A photo-sized bool mask of one COCO segmentation (polygons or RLE), checked first.

    Parameters
    ----------
    segmentation : Any
        The annotation's ``segmentation``: a list of polygons or an RLE dict.
    width, height : int
        The photo's size.
    where : str
        "FILE: annotation ID", to start each message.

    Returns
    -------
    (height, width) bool ndarray

    Raises
    ------
    MaskError
        For anything ``check_polygons`` or ``check_rle`` refuses, or another kind.
    """
    if isinstance(segmentation, list):
        polygons = check_polygons(segmentation, width, height, where)
        from pycocotools import mask as coco_mask

        try:
            with quiet_pycocotools():
                rle = coco_mask.merge(coco_mask.frPyObjects(polygons, height, width))
                return coco_mask.decode(rle).astype(bool)
        except Exception as error:  # noqa: BLE001 - pycocotools raises bare Exception
            raise MaskError(f"{where}: the polygons cannot be drawn ({error})") from None
    if isinstance(segmentation, dict):
        counts = check_rle(segmentation, width, height, where)
        runs = np.repeat(np.arange(len(counts)) % 2, counts).astype(bool)
        return runs.reshape(width, height).T.copy()  # COCO runs go down the columns
    kind = type(segmentation).__name__ if segmentation is not None else "nothing"
    raise MaskError(f"{where}: the segmentation is {kind}, not polygons or an RLE")


def check_polygons(segmentation: list, width: int, height: int, where: str) -> list[list[float]]:
    """Polygons as lists of floats: each 3+ (x, y) points, finite, near the photo, capped.

    Parameters
    ----------
    segmentation : list
        The annotation's polygons, as stored.
    width, height, where
        As for ``annotation_mask``; points may lie at most ``MARGIN`` of the size outside.

    Returns
    -------
    list of list of float
        Safe to give to pycocotools.

    Raises
    ------
    MaskError
        For no polygon, too many polygons or points, a nested or odd-length list,
        non-numbers (booleans included), non-finite numbers, or points far outside.
    """
    if not segmentation:
        raise MaskError(f"{where}: the segmentation has no polygon")
    if len(segmentation) > MAX_POLYGONS:
        raise MaskError(f"{where}: {len(segmentation)} polygons, at most {MAX_POLYGONS}")
    low_x, high_x = -MARGIN * width, (1 + MARGIN) * width
    low_y, high_y = -MARGIN * height, (1 + MARGIN) * height
    points = 0
    for number, polygon in enumerate(segmentation):
        name = f"{where}: polygon {number}"
        if not isinstance(polygon, list) or not all(_is_number(v) for v in polygon):
            raise MaskError(f"{name} is not a flat list of numbers x1, y1, x2, y2, ...")
        if len(polygon) < 6 or len(polygon) % 2:
            raise MaskError(f"{name} has {len(polygon)} numbers; give 3 or more x, y pairs")
        points += len(polygon) // 2
        if points > MAX_POINTS:
            raise MaskError(f"{where}: over {MAX_POINTS} polygon points")
        xs, ys = polygon[0::2], polygon[1::2]
        if not all(map(math.isfinite, polygon)):
            raise MaskError(f"{name} holds a number that is not finite")
        if min(xs) < low_x or max(xs) > high_x or min(ys) < low_y or max(ys) > high_y:
            raise MaskError(f"{name} lies far outside the {width}x{height} photo")
    return [[float(v) for v in polygon] for polygon in segmentation]


def check_rle(rle: dict, width: int, height: int, where: str) -> list[int]:
    """The run lengths of an RLE (counts a list or COCO's compressed string), checked.

    Its size must be the photo's and its counts whole, non-negative and sum to h x w.

    Parameters
    ----------
    rle : dict
        The annotation's ``segmentation``, with ``size`` [h, w] and ``counts``.
    width, height, where
        As for ``annotation_mask``.

    Returns
    -------
    list of int
        The run lengths, down the columns, starting with background.

    Raises
    ------
    MaskError
        For any other size or counts.
    """
    size = rle.get("size")
    if not (isinstance(size, list) and len(size) == 2 and all(_is_int(v) for v in size)):
        raise MaskError(f"{where}: the RLE needs a size [height, width], got {size!r}")
    if size != [height, width]:
        raise MaskError(
            f"{where}: the RLE is {size[1]}x{size[0]} but the photo is {width}x{height}"
        )
    counts = rle.get("counts")
    if isinstance(counts, str):
        counts = compressed_counts(counts, where)
    elif not isinstance(counts, list) or not all(_is_int(c) for c in counts):
        raise MaskError(f"{where}: the RLE counts must be whole numbers or a COCO string")
    if len(counts) > width * height + 1 or any(c < 0 for c in counts):
        raise MaskError(f"{where}: the RLE counts are negative or too many")
    total = sum(counts)
    if total != width * height:
        raise MaskError(f"{where}: the RLE counts sum to {total}, not {height}x{width}")
    return counts


def compressed_counts(text: str, where: str) -> list[int]:
    """The run lengths of COCO's compressed RLE string (pycocotools' ``rleFrString``).

    Parameters
    ----------
    text : str
        The ``counts`` string.
    where
        As for ``annotation_mask``.

    Returns
    -------
    list of int
        Not yet checked against the photo (``check_rle`` does).

    Raises
    ------
    MaskError
        For a character outside COCO's alphabet, an overlong or truncated number.

    Examples
    --------
    >>> compressed_counts("12112", "demo")  # pycocotools.mask.encode of 0110111000
    [1, 2, 1, 3, 3]
    """
    counts: list[int] = []
    value = shift = 0
    for char in text:
        code = ord(char) - 48
        if not 0 <= code < 64 or shift > 30:
            raise MaskError(f"{where}: the RLE counts string is not COCO's compressed RLE")
        value |= (code & 0x1F) << shift
        shift += 5
        if code & 0x20:
            continue
        if code & 0x10:
            value -= 1 << shift
        if len(counts) > 2:
            value += counts[-2]
        counts.append(value)
        value = shift = 0
    if shift:
        raise MaskError(f"{where}: the RLE counts string is truncated")
    return counts
