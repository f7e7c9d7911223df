"""project.json version 2: the document <-> ``Project`` conversion, with full validation.

The document holds no arrays: masks, photos, templates and distance matrices are files
beside it, reached through a ``ProjectFiles`` object (the folder when loading, the
in-memory arrays when a save checks what it is about to write). Every problem raises a
``ProjectError`` subclass naming the file and the field, e.g. ``snapshots[3].bbox``.

Non-finite floats in results (an infinite cost) are written as the strings ``"inf"``,
``"-inf"`` and ``"nan"``, since JSON has no such numbers. Fields added to version 2 later
(``results.headings`` and its ``herd_confidence`` and ``manual``, the link's quality
fields, ``snapshots[].cut_rect`` and ``by_hand``, ``holds``) are optional:
files saved before them load with their defaults.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, fields
from functools import partial
from typing import Any

from herdstudio import __version__
from herdstudio.core.errors import ProjectReferenceError
from herdstudio.core.project.check import Checker, is_template_path, parse_axis
from herdstudio.core.project.holds import decode_holds, encode_holds
from herdstudio.core.project.migrate import SCHEMA_VERSION
from herdstudio.core.project.model import (
    PARAMETER_CHOICES,
    PARAMETER_RANGES,
    RESULT_FIELDS,
    RESULT_TYPES,
    TABLE_FIELDS,
    Distances,
    Link,
    OrderingConstraints,
    Parameters,
    Project,
    Snapshot,
    View,
    ViewAxis,
)
from herdstudio.core.project.result_codec import (
    Entry,
    ProjectFiles,
    decode_result,
    encode_result,
    result_ids,
    snapshot_ids,
)

Document = dict[str, Any]


# ---------------------------------------------------------------------------- decoding


def decode_project(document: Document, files: ProjectFiles, file: str) -> Project:
    """A ``Project`` from a version-2 document, every field checked.

    Parameters
    ----------
    document : dict
        The parsed (and migrated) project.json.
    files : ProjectFiles
        The files it refers to: the folder when loading, the arrays when a save checks.
    file : str
        The file's name, for messages.

    Returns
    -------
    Project
        Without a ``folder`` (the caller sets it).

    Raises
    ------
    ProjectError
        A ``ProjectFormatError``, ``ProjectReferenceError`` or ``ProjectFileError`` naming
        the file and the field, e.g. ``results.cycles.side.order[1]``.
    """
    check = Checker(file)
    check.as_obj(
        document,
        "",
        required=("schema_version", "views", "snapshots"),
        optional=("parameters", "constraints", "holds", "results", "herdstudio"),
    )
    if document["schema_version"] != SCHEMA_VERSION:
        check.fail("schema_version", f"expected {SCHEMA_VERSION}")
    if "herdstudio" in document:
        check.as_str(document["herdstudio"], "herdstudio")
    project = Project(parameters=_decode_parameters(check, document.get("parameters", {})))
    project.views, sizes = _decode_views(check, document["views"], files)
    project.snapshots = _decode_snapshots(check, document["snapshots"], project, sizes, files)
    _decode_constraints(check, document.get("constraints", {}), project)
    project.holds = decode_holds(check, document.get("holds", {}), project)
    _decode_results(check, document.get("results", {}), project, files)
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


def _decode_constraints(check: Checker, data: Any, project: Project) -> None:
    for view, item in check.as_map(data, "constraints").items():
        at = f"constraints.{view}"
        check.known(view, at, project.views, "view")
        check.as_obj(item, at, optional=("extremes", "pinned"))
        extremes = item.get("extremes")
        if extremes is not None:
            check.as_list(extremes, f"{at}.extremes", 2)
            extremes = snapshot_ids(check, extremes, f"{at}.extremes", project, view, unique=False)
        pinned = snapshot_ids(check, item.get("pinned", []), f"{at}.pinned", project, view)
        project.constraints[view] = OrderingConstraints(extremes=extremes, pinned=pinned)


def _decode_results(check: Checker, data: Any, project: Project, files: ProjectFiles) -> None:
    """``results``: each table's entries by key, then the link (every table is optional)."""
    results = check.as_obj(data, "results", optional=RESULT_FIELDS)
    for name in RESULT_FIELDS:
        if name not in TABLE_FIELDS:
            continue
        keyed = project.snapshots if name == "fits" else project.views
        for key, item in check.as_map(results.get(name, {}), f"results.{name}").items():
            at = f"results.{name}.{key}"
            check.known(key, at, keyed, "snapshot" if name == "fits" else "view")
            entry = Entry(project, key, view=key, check=check, files=files)
            getattr(project, name)[key] = decode_result(RESULT_TYPES[name], item, at, entry)
    if results.get("link") is not None:
        entry = Entry(project, "", check=check, files=files)
        project.link = decode_result(Link, results["link"], "results.link", entry)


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

    Parameters
    ----------
    project : Project
        Read only.
    image, template : callable ``(View) -> str``
        The project-relative name of a view's photo and template.
    mask : callable ``(Snapshot) -> str``
        The name of a snapshot's mask file.
    matrix : callable ``(view_id, Distances) -> str``
        The name of a view's distance matrix file.

    Returns
    -------
    dict
        JSON-able; ``dumps_json`` writes it.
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
    entry = partial(Entry, project, matrix=matrix)
    results: dict[str, Any] = {
        name: {
            key: encode_result(value, entry(key, view=key))
            for key, value in getattr(project, name).items()
            if _alive(project, name, key, value)
        }
        for name in RESULT_FIELDS
        if name in TABLE_FIELDS
    }
    link = project.link
    link_ok = link is not None and all(v in views for v in link.views)
    results["link"] = encode_result(link, entry("")) if link_ok else None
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
        "holds": encode_holds(project),
        "results": results,
    }


def _alive(project: Project, name: str, key: str, result: Any) -> bool:
    """Whether a result still refers only to views and snapshots that exist."""
    if name == "fits":
        return key in project.snapshots
    snapshots = project.snapshots
    ids = result_ids(result)
    return key in project.views and all(i in snapshots and snapshots[i].view == key for i in ids)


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
