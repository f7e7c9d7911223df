"""The saved results <-> their project.json entries, from the dataclass fields alone.

Each result field in ``model`` says how the document holds it (``model.saved``: a codec
kind and its options); ``decode_result`` and ``encode_result`` walk those fields, so a
result's fields are declared once. A field with a default is optional in the document
(files saved before it existed load with the default); the ``"key"`` field is the
result's table key and not written. Non-finite floats are written as ``"inf"``,
``"-inf"`` and ``"nan"``, since JSON has no such numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import MISSING, Field, dataclass, field, fields
from functools import cache
from typing import Any, Protocol

import numpy as np

from herdstudio.core.errors import ProjectReferenceError
from herdstudio.core.project.check import Checker
from herdstudio.core.project.model import Distances, Project, Snapshot

PLACEMENT_LIMIT = 1e7
"""Largest |tx|, |ty| and scale of a fit's placement (pixels): far beyond any photo."""
QUATERNION_LIMIT = 1e6


class ProjectFiles(Protocol):
    """Access to the files a document refers to (checked paths, typed errors)."""

    def image_size(self, path: str, field: str) -> tuple[int, int]:
        """The (width, height) ``load_image`` gives for a view's photo."""

    def mask(self, path: str, field: str, shape: tuple[int, int]) -> np.ndarray:
        """A snapshot's bool mask, checked to have ``shape``."""

    def matrix(self, path: str, field: str, size: int) -> np.ndarray:
        """A float64 (size, size) distance matrix."""

    def template(self, path: str, field: str) -> None:
        """Check that a project-relative template file exists."""


@dataclass
class Entry:
    """Where one result is read or written: its key, its view and what it may refer to.

    Attributes
    ----------
    project : Project
    key : str
        The result's key in its table (a view or snapshot id; "" for the link).
    view : str or None
        The view it belongs to.
    check : Checker or None
        Typed reads, for decoding.
    files : ProjectFiles or None
        The folder's files, for decoding (distance matrices).
    matrix : callable or None
        Names a distance matrix's file, for encoding.
    result : Any
        The result being encoded.
    done : dict
        The fields decoded so far.
    """

    project: Project
    key: str
    view: str | None = None
    check: Checker | None = None
    files: ProjectFiles | None = None
    matrix: Callable[[str, Distances], str] | None = None
    result: Any = None
    done: dict[str, Any] = field(default_factory=dict)

    @property
    def snapshots(self) -> Mapping[str, Snapshot]:
        return self.project.snapshots


def _number_out(value: float) -> float | str:
    """A float for JSON: non-finite values become ``"inf"``, ``"-inf"`` or ``"nan"``."""
    value = float(value)
    return value if math.isfinite(value) else str(value)


def _finite(check: Checker, value: Any, field: str, low: float, high: float) -> float:
    """A number in [low, high], NaN and infinities refused."""
    number = check.as_float(value, field, low, high)
    if not math.isfinite(number):
        check.fail(field, f"must be a finite number, got {value!r}")
    return number


def snapshot_ids(
    check: Checker, data: Any, field: str, project: Project, view: str, *, unique: bool = True
) -> tuple[str, ...]:
    """A list of snapshot ids, all of ``view`` (and distinct when ``unique``).

    Parameters
    ----------
    check : Checker
        Fails with the file and field.
    data : Any
        The parsed list.
    field : str
        Its place in the document.
    project : Project
        The snapshots decoded so far.
    view : str
        The view every id must belong to.
    unique : bool
        Refuse an id listed twice.

    Returns
    -------
    tuple of str

    Raises
    ------
    ProjectFormatError
        Not a list of strings, or a duplicate.
    ProjectReferenceError
        An id of no snapshot, or of one of another view.
    """
    ids = [check.as_str(v, f"{field}[{i}]") for i, v in enumerate(check.as_list(data, field))]
    if unique:
        check.unique(ids, field)
    for i, snapshot_id in enumerate(ids):
        check.known(snapshot_id, f"{field}[{i}]", project.snapshots, "snapshot")
        if project.snapshots[snapshot_id].view != view:
            message = f"snapshot {snapshot_id!r} is not in view {view!r}"
            check.fail(f"{field}[{i}]", message, ProjectReferenceError)
    return tuple(ids)


# ------------------------------------------------------------------- one codec per kind
# decode(entry, value, field, options) -> value; encode(entry, value, options) -> JSON


def _ids(entry: Entry, value: Any, at: str, options: Mapping) -> tuple[str, ...]:
    check = entry.check
    if "length" in options:
        check.as_list(value, at, options["length"])
    unique = options.get("unique", True)
    return snapshot_ids(check, value, at, entry.project, entry.view, unique=unique)


def _choice(entry: Entry, value: Any, at: str, options: Mapping) -> str:
    text = entry.check.as_str(value, at)
    choices = options["choices"]
    if text not in choices:
        names = ", ".join(choices[:-1]) + f" or {choices[-1]}"
        entry.check.fail(at, f"must be {names}, got {text!r}")
    return text


def _fraction(entry: Entry, value: Any, at: str, options: Mapping) -> float | None:
    if value is None and options.get("default", MISSING) is None:
        return None
    return _finite(entry.check, value, at, 0.0, 1.0)


def _numbers(entry: Entry, value: Any, at: str, options: Mapping) -> tuple[float, ...]:
    values = entry.check.as_list(value, at)
    if not values and "empty" in options:
        entry.check.fail(at, f"is empty: {options['empty']}")
    return tuple(entry.check.as_float(v, f"{at}[{i}]") for i, v in enumerate(values))


def _named_numbers(entry: Entry, value: Any, at: str, _options: Mapping) -> dict[str, float]:
    items = entry.check.as_map(value, at).items()
    return {k: entry.check.as_float(v, f"{at}.{k}") for k, v in items}


def _texts(entry: Entry, value: Any, at: str, _options: Mapping) -> tuple[str, ...]:
    items = entry.check.as_list(value, at)
    return tuple(entry.check.as_str(v, f"{at}[{i}]") for i, v in enumerate(items))


def _by_snapshot(entry: Entry, value: Any, at: str, options: Mapping) -> dict[str, Any]:
    """A map by snapshot id; entries of snapshots deleted since are dropped."""
    decode = CODECS[options["each"]][0]
    items = entry.check.as_map(value, at).items()
    return {k: decode(entry, v, f"{at}.{k}", options) for k, v in items if k in entry.snapshots}


def _ids_among(entry: Entry, value: Any, at: str, options: Mapping) -> tuple[str, ...]:
    """Ids kept only where the result's field ``among`` holds them."""
    among = entry.done[options["among"]]
    return tuple(t for t in _texts(entry, value, at, options) if t in among)


def _pose(entry: Entry, value: Any, at: str, _options: Mapping) -> dict[str, tuple]:
    items = entry.check.as_map(value, at).items()
    return {j: _quaternion(entry.check, q, f"{at}.{j}") for j, q in items}


def _quaternion(check: Checker, data: Any, field: str) -> tuple[float, float, float, float]:
    w, x, y, z = (check.as_float(v, field) for v in check.as_list(data, field, 4))
    finite_ = all(math.isfinite(v) and abs(v) <= QUATERNION_LIMIT for v in (w, x, y, z))
    if not finite_ or math.sqrt(w * w + x * x + y * y + z * z) < 1e-9:
        check.fail(field, f"{[w, x, y, z]} is not a valid rotation")
    return (w, x, y, z)


def _placement(entry: Entry, value: Any, at: str, _options: Mapping) -> dict[str, float | bool]:
    """A fit's placement: finite tx, ty and a positive scale (pixels), and flip."""
    check, limit = entry.check, PLACEMENT_LIMIT
    data = check.as_obj(value, at, required=("tx", "ty", "scale"), optional=("flip",))
    placement: dict[str, float | bool] = {
        "tx": _finite(check, data["tx"], f"{at}.tx", -limit, limit),
        "ty": _finite(check, data["ty"], f"{at}.ty", -limit, limit),
        "scale": _finite(check, data["scale"], f"{at}.scale", 0.0, limit),
    }
    if "flip" in data:
        flip = data["flip"]
        placement["flip"] = flip if isinstance(flip, bool) else check.as_float(flip, f"{at}.flip")
    return placement


def _matrix(entry: Entry, value: Any, at: str, _options: Mapping) -> np.ndarray:
    path = entry.check.as_str(value, at)
    return entry.files.matrix(path, at, len(entry.done["snapshot_ids"]))


def _views(entry: Entry, value: Any, at: str, _options: Mapping) -> tuple[str, str]:
    views = entry.check.as_list(value, at, 2)
    for i, view in enumerate(views):
        entry.check.known(
            entry.check.as_str(view, f"{at}[{i}]"), f"{at}[{i}]", entry.project.views, "view"
        )
    return (views[0], views[1])


def _pairs(entry: Entry, value: Any, at: str, _options: Mapping) -> tuple[tuple[int, int], ...]:
    check = entry.check
    listed = check.as_list(value, at)
    if not listed:
        check.fail(at, "is empty: a link pairs at least one frame")
    pairs = []
    for i, pair in enumerate(listed):
        field_ = f"{at}[{i}]"
        a, b = (check.as_int(v, field_, 0, len(listed) - 1) for v in check.as_list(pair, field_, 2))
        pairs.append((a, b))
    return tuple(pairs)


def _shift(entry: Entry, value: Any, at: str, _options: Mapping) -> int:
    """A link's shift: one of its costs, and within its pairs (decoded before it)."""
    longest = min(len(entry.done["pairs"]), len(entry.done["costs"]))
    return entry.check.as_int(value, at, 0, longest - 1)


def _same(entry: Entry, value: Any, _options: Mapping) -> Any:
    return value


def _kept(entry: Entry, value: Mapping | tuple, _options: Mapping) -> Any:
    """Only the entries of snapshots that still exist (a map or a tuple of ids)."""
    if isinstance(value, Mapping):
        return {k: v for k, v in value.items() if k in entry.snapshots}
    return [k for k in value if k in entry.snapshots]


def _fraction_out(_entry: Entry, value: float | None, _options: Mapping) -> float | str | None:
    return None if value is None else _number_out(value)


CODECS: dict[str, tuple[Callable[..., Any], Callable[..., Any]]] = {
    "ids": (_ids, lambda _e, v, _o: list(v)),
    "text": (lambda e, v, at, _o: e.check.as_str(v, at), _same),
    "choice": (_choice, _same),
    "flag": (lambda e, v, at, _o: e.check.as_bool(v, at), lambda _e, v, _o: bool(v)),
    "number": (lambda e, v, at, _o: e.check.as_float(v, at), lambda _e, v, _o: _number_out(v)),
    "fraction": (_fraction, _fraction_out),
    "numbers": (_numbers, lambda _e, v, _o: [_number_out(x) for x in v]),
    "named_numbers": (_named_numbers, lambda _e, v, _o: {k: _number_out(x) for k, x in v.items()}),
    "texts": (_texts, lambda _e, v, _o: list(v)),
    "by_snapshot": (_by_snapshot, _kept),
    "ids_among": (_ids_among, _kept),
    "pose": (_pose, lambda _e, v, _o: {j: [_number_out(x) for x in q] for j, q in v.items()}),
    "placement": (
        _placement,
        lambda _e, v, _o: {k: x if isinstance(x, bool) else _number_out(x) for k, x in v.items()},
    ),
    "matrix": (_matrix, lambda e, _v, _o: e.matrix(e.key, e.result)),
    "views": (_views, lambda _e, v, _o: list(v)),
    "pairs": (_pairs, lambda _e, v, _o: [[int(a), int(b)] for a, b in v]),
    "shift": (_shift, lambda _e, v, _o: int(v)),
}
"""Each kind of ``model.saved`` field: (decode, encode)."""


def result_ids(result: Any) -> list[str]:
    """The snapshot ids a result's ``"ids"`` fields hold (a cycle's order, outliers...).

    Parameters
    ----------
    result : object
        A result dataclass of ``model``.

    Returns
    -------
    list of str
        Empty for a result without such fields (a fit, a heading, the link).
    """
    listed = _saved_fields(type(result))
    return [i for f in listed if f.kind == "ids" for i in getattr(result, f.name)]


@dataclass(frozen=True)
class _Saved:
    """One saved field of a result type, with its codec and options looked up once."""

    name: str
    kind: str
    options: Mapping[str, Any]
    required: bool

    @property
    def codec(self) -> tuple[Callable[..., Any], Callable[..., Any]]:
        return CODECS[self.kind]


@cache
def _saved_fields(cls: type) -> tuple[_Saved, ...]:
    """The fields of ``cls`` the document holds, in decoding order (``after`` ones last)."""
    listed = [
        _Saved(f.name, f.metadata["saved"], {**f.metadata, "default": f.default}, _no_default(f))
        for f in fields(cls)
        if f.metadata.get("saved") != "key"
    ]
    return tuple(sorted(listed, key=lambda f: "after" in f.options))


def _no_default(f: Field) -> bool:
    return f.default is MISSING and f.default_factory is MISSING


def decode_result(cls: type, item: Any, at: str, entry: Entry) -> Any:
    """One result of type ``cls`` from its document entry at ``at``, checked field by field.

    Parameters
    ----------
    cls : type
        A result dataclass of ``model`` (``Distances``, ``Cycle``, ``Fit``, ``Heading``,
        ``Link``).
    item : Any
        The entry as parsed from JSON.
    at : str
        Its place in the document, for error messages (``results.cycles.side``).
    entry : Entry
        The key, view, checker and files it is read with.

    Returns
    -------
    object of type ``cls``

    Raises
    ------
    ProjectError
        A ``ProjectFormatError`` or ``ProjectReferenceError`` naming the field.
    """
    saved = _saved_fields(cls)
    required = tuple(f.name for f in saved if f.required)
    optional = tuple(f.name for f in saved if not f.required)
    entry.check.as_obj(item, at, required=required, optional=optional)
    entry.done = {f.name: entry.key for f in fields(cls) if f.metadata.get("saved") == "key"}
    for f in saved:  # in order: a field decoded ``after`` others finds them in ``done``
        if f.name in item:
            entry.done[f.name] = f.codec[0](entry, item[f.name], f"{at}.{f.name}", f.options)
    return cls(**entry.done)


def encode_result(result: Any, entry: Entry) -> dict[str, Any]:
    """The document entry of one result: every field but its key, as its codec writes it.

    Parameters
    ----------
    result : object
        A result dataclass of ``model``.
    entry : Entry
        Its key, and what it may refer to (entries of deleted snapshots are left out).

    Returns
    -------
    dict
        JSON-able values only.
    """
    entry.result = result
    return {
        f.name: f.codec[1](entry, getattr(result, f.name), f.options)
        for f in _saved_fields(type(result))
    }
