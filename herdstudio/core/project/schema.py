"""project.json version 2: the document <-> ``Project`` conversion, with full validation.

The document holds no arrays: masks, photos, templates and distance matrices are files
beside it, reached through a ``ProjectFiles`` object (the folder when loading, the
in-memory arrays when a save checks what it is about to write). Every problem raises a
``ProjectError`` subclass naming the file and the field, e.g. ``snapshots[3].bbox``.

Non-finite floats in results (an infinite cost) are written as the strings ``"inf"``,
``"-inf"`` and ``"nan"``, since JSON has no such numbers. Fields added to version 2 later
(``results.headings`` and its ``herd_confidence`` and ``manual``, the link's quality
fields, ``snapshots[].cut_rect`` and ``by_hand``) are optional:
files saved before them load with their defaults.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, fields
from typing import Any, Protocol

import numpy as np

from herdstudio import __version__
from herdstudio.core.errors import ProjectReferenceError
from herdstudio.core.project.check import Checker, is_template_path, parse_axis
from herdstudio.core.project.migrate import SCHEMA_VERSION
from herdstudio.core.project.model import (
    PARAMETER_CHOICES,
    PARAMETER_RANGES,
    RESULT_FIELDS,
    Cycle,
    Distances,
    Fit,
    Heading,
    Link,
    OrderingConstraints,
    Parameters,
    Project,
    Snapshot,
    View,
    ViewAxis,
)

Document = dict[str, Any]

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


def _number_out(value: float) -> float | str:
    """A float for JSON: non-finite values become ``"inf"``, ``"-inf"`` or ``"nan"``."""
    value = float(value)
    return value if math.isfinite(value) else str(value)


# ---------------------------------------------------------------------------- decoding


def decode_project(document: Document, files: ProjectFiles, file: str) -> Project:
    """A ``Project`` from a version-2 document; raises a ``ProjectError`` on any problem."""
    check = Checker(file)
    check.as_obj(
        document,
        "",
        required=("schema_version", "views", "snapshots"),
        optional=("parameters", "constraints", "results", "herdstudio"),
    )
    if document["schema_version"] != SCHEMA_VERSION:
        check.fail("schema_version", f"expected {SCHEMA_VERSION}")
    if "herdstudio" in document:
        check.as_str(document["herdstudio"], "herdstudio")
    project = Project(parameters=_decode_parameters(check, document.get("parameters", {})))
    project.views, sizes = _decode_views(check, document["views"], files)
    project.snapshots = _decode_snapshots(check, document["snapshots"], project, sizes, files)
    _decode_constraints(check, document.get("constraints", {}), project)
    results = check.as_obj(document.get("results", {}), "results", optional=RESULT_FIELDS)
    _decode_headings(check, results.get("headings", {}), project)
    _decode_distances(check, results.get("distances", {}), project, files)
    _decode_cycles(check, results.get("cycles", {}), project)
    _decode_fits(check, results.get("fits", {}), project)
    if results.get("link") is not None:
        project.link = _decode_link(check, results["link"], project)
    return project


def _decode_parameters(check: Checker, data: Any) -> Parameters:
    names = tuple(f.name for f in fields(Parameters))
    check.as_obj(data, "parameters", optional=names)
    defaults = Parameters()
    values = {}
    for name, value in data.items():
        field, default = f"parameters.{name}", getattr(defaults, name)
        low, high = PARAMETER_RANGES.get(name, (-math.inf, math.inf))
        if isinstance(default, bool):
            values[name] = check.as_bool(value, field)
        elif isinstance(default, int):
            values[name] = check.as_int(value, field, low, high)
        elif isinstance(default, float):
            values[name] = check.as_float(value, field, low, high)
            if not math.isfinite(values[name]):
                check.fail(field, "must be finite")
        else:
            values[name] = check.as_str(value, field)
    _check_choices(check, values)
    return Parameters(**values)


def _check_choices(check: Checker, values: dict[str, Any]) -> None:
    """Text parameters must name a method the stages know (else ``run`` would fail later)."""
    for name, choices in PARAMETER_CHOICES.items():
        if name in values and values[name] not in choices:
            message = f"unknown value {values[name]!r}: use one of {', '.join(choices)}"
            check.fail(f"parameters.{name}", message)


def _decode_views(
    check: Checker, data: Any, files: ProjectFiles
) -> tuple[dict[str, View], dict[str, tuple[int, int]]]:
    """The views, and the (width, height) of each view's photo as ``load_image`` gives it."""
    views: dict[str, View] = {}
    sizes: dict[str, tuple[int, int]] = {}
    for i, item in enumerate(check.as_list(data, "views")):
        at = f"views[{i}]"
        check.as_obj(item, at, required=("id", "image"), optional=("axis", "template"))
        view_id = check.as_id(item["id"], f"{at}.id")
        if view_id in views:
            check.fail(f"{at}.id", f"duplicate view id {view_id!r}", ProjectReferenceError)
        image = check.as_str(item["image"], f"{at}.image")
        sizes[view_id] = files.image_size(image, f"{at}.image")
        try:
            axis = parse_axis(item.get("axis", "side"))
        except ValueError as error:
            check.fail(f"{at}.axis", str(error))
        template = check.as_str(item.get("template", "quadruped"), f"{at}.template")
        if is_template_path(template):
            files.template(template, f"{at}.template")
        views[view_id] = View(id=view_id, image=image, axis=axis, template=template)
    return views, sizes


def _decode_snapshots(
    check: Checker,
    data: Any,
    project: Project,
    sizes: dict[str, tuple[int, int]],
    files: ProjectFiles,
) -> dict[str, Snapshot]:
    snapshots: dict[str, Snapshot] = {}
    for i, item in enumerate(check.as_list(data, "snapshots")):
        at = f"snapshots[{i}]"
        check.as_obj(
            item,
            at,
            required=("id", "view", "mask", "bbox"),
            optional=("flipped", "excluded", "name", "cut_rect", "by_hand"),
        )
        snapshot_id = check.as_id(item["id"], f"{at}.id")
        if snapshot_id in snapshots or snapshot_id in project.views:
            what = "snapshot" if snapshot_id in snapshots else "view"
            check.fail(f"{at}.id", f"{snapshot_id!r} is already a {what} id", ProjectReferenceError)
        view = check.known(
            check.as_str(item["view"], f"{at}.view"), f"{at}.view", project.views, "view"
        )
        x, y, w, h = _box_in_photo(check, item["bbox"], f"{at}.bbox", sizes[view])
        rect = item.get("cut_rect")
        if rect is not None:
            rect = _box_in_photo(check, rect, f"{at}.cut_rect", sizes[view])
        mask = files.mask(check.as_str(item["mask"], f"{at}.mask"), f"{at}.mask", (h, w))
        snapshots[snapshot_id] = Snapshot(
            id=snapshot_id,
            view=view,
            mask=mask,
            bbox=(x, y, w, h),
            flipped=check.as_bool(item.get("flipped", False), f"{at}.flipped"),
            excluded=check.as_bool(item.get("excluded", False), f"{at}.excluded"),
            name=check.as_str(item.get("name", ""), f"{at}.name", empty=True),
            cut_rect=rect,
            by_hand=check.as_bool(item.get("by_hand", False), f"{at}.by_hand"),
        )
    return snapshots


def _box_in_photo(
    check: Checker, data: Any, field: str, size: tuple[int, int]
) -> tuple[int, int, int, int]:
    """An [x, y, w, h] box of whole pixels inside a (width, height) photo."""
    box = check.as_list(data, field, 4)
    x, y = (check.as_int(v, field, 0) for v in box[:2])
    w, h = (check.as_int(v, field, 1) for v in box[2:])
    width, height = size
    if x + w > width or y + h > height:
        check.fail(field, f"{[x, y, w, h]} reaches outside the {width}x{height} photo")
    return x, y, w, h


def _snapshot_ids(
    check: Checker, data: Any, field: str, project: Project, view: str, *, unique: bool = True
) -> tuple[str, ...]:
    """A list of snapshot ids, all of ``view`` (and distinct when ``unique``)."""
    ids = [check.as_str(v, f"{field}[{i}]") for i, v in enumerate(check.as_list(data, field))]
    if unique:
        check.unique(ids, field)
    for i, snapshot_id in enumerate(ids):
        check.known(snapshot_id, f"{field}[{i}]", project.snapshots, "snapshot")
        if project.snapshots[snapshot_id].view != view:
            message = f"snapshot {snapshot_id!r} is not in view {view!r}"
            check.fail(f"{field}[{i}]", message, ProjectReferenceError)
    return tuple(ids)


def _decode_constraints(check: Checker, data: Any, project: Project) -> None:
    for view, item in check.as_map(data, "constraints").items():
        at = f"constraints.{view}"
        check.known(view, at, project.views, "view")
        check.as_obj(item, at, optional=("extremes", "pinned"))
        extremes = item.get("extremes")
        if extremes is not None:
            check.as_list(extremes, f"{at}.extremes", 2)
            extremes = _snapshot_ids(check, extremes, f"{at}.extremes", project, view, unique=False)
        pinned = _snapshot_ids(check, item.get("pinned", []), f"{at}.pinned", project, view)
        project.constraints[view] = OrderingConstraints(extremes=extremes, pinned=pinned)


def _decode_distances(check: Checker, data: Any, project: Project, files: ProjectFiles) -> None:
    for view, item in check.as_map(data, "results.distances").items():
        at = f"results.distances.{view}"
        check.known(view, at, project.views, "view")
        check.as_obj(item, at, required=("snapshot_ids", "matrix", "inputs"))
        ids = _snapshot_ids(check, item["snapshot_ids"], f"{at}.snapshot_ids", project, view)
        path = check.as_str(item["matrix"], f"{at}.matrix")
        project.distances[view] = Distances(
            snapshot_ids=ids,
            matrix=files.matrix(path, f"{at}.matrix", len(ids)),
            inputs=check.as_str(item["inputs"], f"{at}.inputs"),
        )


def _decode_cycles(check: Checker, data: Any, project: Project) -> None:
    for view, item in check.as_map(data, "results.cycles").items():
        at = f"results.cycles.{view}"
        check.known(view, at, project.views, "view")
        required = ("order", "kind", "cost", "terms", "outliers", "extremes", "inputs")
        check.as_obj(item, at, required=required)
        kind = check.as_str(item["kind"], f"{at}.kind")
        if kind not in ("half", "full"):
            check.fail(f"{at}.kind", f"must be half or full, got {kind!r}")
        terms = check.as_map(item["terms"], f"{at}.terms")
        check.as_list(item["extremes"], f"{at}.extremes", 2)
        ids = {
            key: _snapshot_ids(
                check, item[key], f"{at}.{key}", project, view, unique=key != "extremes"
            )
            for key in ("order", "outliers", "extremes")
        }
        project.cycles[view] = Cycle(
            view=view,
            order=ids["order"],
            kind=kind,
            cost=check.as_float(item["cost"], f"{at}.cost"),
            terms={k: check.as_float(v, f"{at}.terms.{k}") for k, v in terms.items()},
            outliers=ids["outliers"],
            extremes=(ids["extremes"][0], ids["extremes"][1]),
            inputs=check.as_str(item["inputs"], f"{at}.inputs"),
        )


def _decode_fits(check: Checker, data: Any, project: Project) -> None:
    for snapshot_id, item in check.as_map(data, "results.fits").items():
        at = f"results.fits.{snapshot_id}"
        check.known(snapshot_id, at, project.snapshots, "snapshot")
        required = ("template", "pose", "placement", "iou", "inputs")
        check.as_obj(item, at, required=required, optional=("locked", "manual"))
        pose = check.as_map(item["pose"], f"{at}.pose")
        placement = check.as_map(item["placement"], f"{at}.placement")
        locked = check.as_list(item.get("locked", []), f"{at}.locked")
        project.fits[snapshot_id] = Fit(
            snapshot_id=snapshot_id,
            template=check.as_str(item["template"], f"{at}.template"),
            pose={j: _quaternion(check, q, f"{at}.pose.{j}") for j, q in pose.items()},
            placement=_placement(check, placement, f"{at}.placement"),
            iou=_finite(check, item["iou"], f"{at}.iou", 0.0, 1.0),
            inputs=check.as_str(item["inputs"], f"{at}.inputs"),
            locked=tuple(check.as_str(v, f"{at}.locked[{i}]") for i, v in enumerate(locked)),
            manual=check.as_bool(item.get("manual", False), f"{at}.manual"),
        )


def _decode_headings(check: Checker, data: Any, project: Project) -> None:
    """``results.headings`` (optional; older projects have none and get it on the next run)."""
    for view, item in check.as_map(data, "results.headings").items():
        at = f"results.headings.{view}"
        check.known(view, at, project.views, "view")
        check.as_obj(
            item,
            at,
            required=("facing", "snapshots", "confidence", "digests", "inputs"),
            optional=("herd_confidence", "manual"),
        )
        maps = {}
        for key in ("snapshots", "confidence", "digests"):
            entries = check.as_map(item[key], f"{at}.{key}")
            maps[key] = {k: v for k, v in entries.items() if k in project.snapshots}
        if item["facing"] not in ("left", "right"):
            check.fail(at, "the herd's facing must be 'left' or 'right'")
        if any(f not in ("left", "right", "unknown") for f in maps["snapshots"].values()):
            check.fail(at, "facings must be 'left', 'right' or 'unknown'")
        herd_confidence = item.get("herd_confidence")
        manual = check.as_list(item.get("manual", []), f"{at}.manual")
        project.headings[view] = Heading(
            view=view,
            facing=item["facing"],
            snapshots=maps["snapshots"],
            confidence={
                k: _finite(check, v, f"{at}.confidence.{k}", 0.0, 1.0)
                for k, v in maps["confidence"].items()
            },
            digests={k: check.as_str(v, f"{at}.digests.{k}") for k, v in maps["digests"].items()},
            inputs=check.as_str(item["inputs"], f"{at}.inputs"),
            herd_confidence=None
            if herd_confidence is None
            else check.as_float(herd_confidence, f"{at}.herd_confidence", 0.0, 1.0),
            manual=tuple(
                sid
                for i, v in enumerate(manual)
                if (sid := check.as_str(v, f"{at}.manual[{i}]")) in maps["snapshots"]
            ),
        )


def _quaternion(check: Checker, data: Any, field: str) -> tuple[float, float, float, float]:
    w, x, y, z = (check.as_float(v, field) for v in check.as_list(data, field, 4))
    finite = all(math.isfinite(v) and abs(v) <= QUATERNION_LIMIT for v in (w, x, y, z))
    if not finite or math.sqrt(w * w + x * x + y * y + z * z) < 1e-9:
        check.fail(field, f"{[w, x, y, z]} is not a valid rotation")
    return (w, x, y, z)


def _finite(check: Checker, value: Any, field: str, low: float, high: float) -> float:
    """A number in [low, high], NaN and infinities refused."""
    number = check.as_float(value, field, low, high)
    if not math.isfinite(number):
        check.fail(field, f"must be a finite number, got {value!r}")
    return number


def _placement(check: Checker, data: dict, field: str) -> dict[str, float | bool]:
    """A fit's placement: finite tx, ty and a positive scale (pixels), and flip."""
    check.as_obj(data, field, required=("tx", "ty", "scale"), optional=("flip",))
    limit = PLACEMENT_LIMIT
    placement: dict[str, float | bool] = {
        "tx": _finite(check, data["tx"], f"{field}.tx", -limit, limit),
        "ty": _finite(check, data["ty"], f"{field}.ty", -limit, limit),
        "scale": _finite(check, data["scale"], f"{field}.scale", 0.0, limit),
    }
    if "flip" in data:
        placement["flip"] = _placement_value(check, data["flip"], f"{field}.flip")
    return placement


def _placement_value(check: Checker, value: Any, field: str) -> float | bool:
    return value if isinstance(value, bool) else check.as_float(value, field)


def _decode_link(check: Checker, data: Any, project: Project) -> Link:
    at = "results.link"
    check.as_obj(
        data,
        at,
        required=("views", "shift", "reversed", "costs", "pairs", "inputs"),
        optional=("method", "costs_forward", "costs_reversed", "confidence", "ambiguous"),
    )
    views = check.as_list(data["views"], f"{at}.views", 2)
    for i, view in enumerate(views):
        field = f"{at}.views[{i}]"
        check.known(check.as_str(view, field), field, project.views, "view")
    listed = check.as_list(data["pairs"], f"{at}.pairs")
    length = len(listed)
    if not length:
        check.fail(f"{at}.pairs", "is empty: a link pairs at least one frame")
    pairs = []
    for i, pair in enumerate(listed):
        a, b = (
            check.as_int(v, f"{at}.pairs[{i}]", 0, length - 1)
            for v in check.as_list(pair, f"{at}.pairs[{i}]", 2)
        )
        pairs.append((a, b))
    costs = check.as_list(data["costs"], f"{at}.costs")
    if not costs:
        check.fail(f"{at}.costs", "is empty: a link has a cost per shift")
    return Link(
        views=(views[0], views[1]),
        shift=check.as_int(data["shift"], f"{at}.shift", 0, min(length, len(costs)) - 1),
        reversed=check.as_bool(data["reversed"], f"{at}.reversed"),
        costs=tuple(check.as_float(v, f"{at}.costs[{i}]") for i, v in enumerate(costs)),
        pairs=tuple(pairs),
        inputs=check.as_str(data["inputs"], f"{at}.inputs"),
        **_decode_link_quality(check, data, at),
    )


def _decode_link_quality(check: Checker, data: Any, at: str) -> dict[str, Any]:
    """The optional fields of a link (method, both directions' costs, confidence)."""
    out: dict[str, Any] = {}
    if "method" in data:
        out["method"] = check.as_str(data["method"], f"{at}.method")
    for key in ("costs_forward", "costs_reversed"):
        if key in data:
            values = check.as_list(data[key], f"{at}.{key}")
            out[key] = tuple(check.as_float(v, f"{at}.{key}[{i}]") for i, v in enumerate(values))
    if data.get("confidence") is not None:
        out["confidence"] = _finite(check, data["confidence"], f"{at}.confidence", 0.0, 1.0)
    if "ambiguous" in data:
        out["ambiguous"] = check.as_bool(data["ambiguous"], f"{at}.ambiguous")
    return out


# ---------------------------------------------------------------------------- encoding


def encode_project(
    project: Project,
    *,
    image: Callable[[View], str],
    template: Callable[[View], str],
    mask: Callable[[Snapshot], str],
    matrix: Callable[[str, Distances], str],
) -> Document:
    """The version-2 document of a project; the callbacks name (and plan) each file.

    Results and constraints that refer to deleted snapshots or views are left out: they
    are stale by definition and would make the file fail its own validation.
    """
    views, snapshots = project.views, project.snapshots

    def alive(ids: tuple | list, view: str) -> bool:
        return all(i in snapshots and snapshots[i].view == view for i in ids)

    constraints = {}
    for view, c in project.constraints.items():
        if view in views:
            extremes = list(c.extremes) if c.extremes and alive(c.extremes, view) else None
            pinned = list(dict.fromkeys(i for i in c.pinned if alive([i], view)))
            constraints[view] = {"extremes": extremes, "pinned": pinned}
    distances = {
        view: {"snapshot_ids": list(d.snapshot_ids), "matrix": matrix(view, d), "inputs": d.inputs}
        for view, d in project.distances.items()
        if view in views and alive(d.snapshot_ids, view)
    }
    cycles = {
        view: _encode_cycle(c)
        for view, c in project.cycles.items()
        if view in views and alive((*c.order, *c.outliers, *c.extremes), view)
    }
    fits = {sid: _encode_fit(f) for sid, f in project.fits.items() if sid in snapshots}
    link = project.link
    link_ok = link is not None and all(v in views for v in link.views)
    results: dict[str, Any] = {
        "distances": distances,
        "cycles": cycles,
        "fits": fits,
        "link": _encode_link(link) if link_ok else None,
        "headings": {
            view: _encode_heading(h, snapshots)
            for view, h in project.headings.items()
            if view in views
        },
    }
    return {
        "schema_version": SCHEMA_VERSION,
        "herdstudio": __version__,
        "parameters": asdict(project.parameters),
        "views": [
            {"id": v.id, "image": image(v), "axis": _encode_axis(v.axis), "template": template(v)}
            for v in views.values()
        ],
        "snapshots": [_encode_snapshot(s, mask(s)) for s in snapshots.values()],
        "constraints": constraints,
        "results": results,
    }


def _encode_axis(axis: ViewAxis) -> str | list[float]:
    return axis if isinstance(axis, str) else [float(v) for v in axis]


def _encode_snapshot(s: Snapshot, mask_path: str) -> dict:
    """A snapshot's entry; ``cut_rect`` only when known (masks from files have none),
    ``by_hand`` only when set."""
    entry = {
        "id": s.id,
        "view": s.view,
        "mask": mask_path,
        "bbox": [int(v) for v in s.bbox],
        "flipped": bool(s.flipped),
        "excluded": bool(s.excluded),
        "name": s.name,
    }
    if s.cut_rect is not None:
        entry["cut_rect"] = [int(v) for v in s.cut_rect]
    if s.by_hand:
        entry["by_hand"] = True
    return entry


def _encode_cycle(c: Cycle) -> dict:
    return {
        "order": list(c.order),
        "kind": c.kind,
        "cost": _number_out(c.cost),
        "terms": {k: _number_out(v) for k, v in c.terms.items()},
        "outliers": list(c.outliers),
        "extremes": list(c.extremes),
        "inputs": c.inputs,
    }


def _encode_fit(f: Fit) -> dict:
    return {
        "template": f.template,
        "pose": {j: [_number_out(v) for v in q] for j, q in f.pose.items()},
        "placement": {
            k: v if isinstance(v, bool) else _number_out(v) for k, v in f.placement.items()
        },
        "iou": _number_out(f.iou),
        "inputs": f.inputs,
        "locked": list(f.locked),
        "manual": bool(f.manual),
    }


def _encode_heading(h: Heading, snapshots: dict[str, Snapshot]) -> dict:
    return {
        "facing": h.facing,
        "snapshots": {k: v for k, v in h.snapshots.items() if k in snapshots},
        "confidence": {k: v for k, v in h.confidence.items() if k in snapshots},
        "digests": {k: v for k, v in h.digests.items() if k in snapshots},
        "inputs": h.inputs,
        "herd_confidence": h.herd_confidence,
        "manual": [k for k in h.manual if k in snapshots],
    }


def _encode_link(link: Link) -> dict:
    return {
        "views": list(link.views),
        "shift": int(link.shift),
        "reversed": bool(link.reversed),
        "costs": [_number_out(v) for v in link.costs],
        "pairs": [[int(a), int(b)] for a, b in link.pairs],
        "inputs": link.inputs,
        "method": link.method,
        "costs_forward": [_number_out(v) for v in link.costs_forward],
        "costs_reversed": [_number_out(v) for v in link.costs_reversed],
        "confidence": None if link.confidence is None else _number_out(link.confidence),
        "ambiguous": bool(link.ambiguous),
    }
