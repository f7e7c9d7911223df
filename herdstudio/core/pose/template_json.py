"""Template JSON files: the built-in templates, loading, validating and writing a template.

A template file is one JSON object: ``version`` (``FORMAT_VERSION``), ``name``,
``description``, ``width_factor`` and a list of ``joints``, each with a ``name``, its
``parent`` (none for the root), ``offset`` or ``direction`` + ``length``, and optionally
``width``, ``limits`` and ``mirror`` (their meaning: ``skeleton``). Every check raises a
TemplateError naming the template and the joint. Apart from the ``Template`` type because
most code only uses a template and never reads its file format.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import herdstudio
from herdstudio.core.errors import TemplateError
from herdstudio.core.pose.skeleton import LIMIT_LOWER, LIMIT_UPPER, LIMIT_VIEWS, Joint, Template

FORMAT_VERSION = 1
_TEMPLATE_KEYS = {"version", "name", "description", "width_factor", "joints"}
_JOINT_KEYS = {"name", "parent", "offset", "direction", "length", "width", "limits", "mirror"}


def builtin_templates() -> tuple[str, ...]:
    """Names of the templates shipped in ``resources/skeletons``, sorted.

    Returns
    -------
    tuple of str
    """
    folder = herdstudio.resources_dir() / "skeletons"
    return tuple(sorted(p.stem for p in folder.glob("*.json")))


def load_template(name_or_path: str | Path) -> Template:
    """A built-in template by name (``"horse"``) or a template JSON file by path.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        A built-in name (``builtin_templates()``) or a template JSON file.

    Returns
    -------
    Template
        Joints with their parents and rest offsets in model coordinates (x forward, y up,
        z towards the side camera) and joint limits per view.

    Raises
    ------
    TemplateError
        An unknown name, or a file that is missing, unreadable or not a valid template.
    """
    text = str(name_or_path)
    is_path = isinstance(name_or_path, Path) or text.endswith(".json") or "/" in text
    if not is_path and "\\" not in text:
        path = herdstudio.resources_dir() / "skeletons" / f"{text}.json"
        if not path.is_file():
            known = ", ".join(builtin_templates())
            raise TemplateError(
                f"unknown template {text!r}: the built-in templates are {known}, "
                "or give the path of a template .json file"
            )
        source = text
    else:
        path = Path(name_or_path)
        source = str(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise TemplateError(f"template file {path} does not exist") from None
    except OSError as error:
        raise TemplateError(f"cannot read template file {path}: {error.strerror}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise TemplateError(f"template file {path} is not valid JSON: {error}") from None
    return template_from_json(data, default_name=path.stem, source=source)


def template_from_json(data: Any, *, default_name: str = "template", source: str = "") -> Template:
    """Validate a template's JSON object and build the ``Template``.

    Parameters
    ----------
    data : Any
        The parsed template file.
    default_name : str
        The name used when the file has none (and in messages).
    source : str
        Where it came from, kept on the template.

    Returns
    -------
    Template

    Raises
    ------
    TemplateError
        For unknown keys, a bad name, version or width factor, no joints, a cycle, a
        missing parent, a zero-length bone or bad mirrors.
    """
    if not isinstance(data, dict):
        raise TemplateError(f"template {default_name!r}: expected a JSON object at the top")
    _reject_unknown_keys(data, _TEMPLATE_KEYS, f"template {default_name!r}")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise TemplateError(f"template {default_name!r}: 'name' must be a non-empty string")
    version = data.get("version", FORMAT_VERSION)
    if version != FORMAT_VERSION:
        raise TemplateError(f"template {name!r}: unsupported version {version!r}")
    factor = _number(data.get("width_factor", 0.4), f"template {name!r}: width_factor")
    if factor <= 0:
        raise TemplateError(f"template {name!r}: width_factor must be > 0")
    raw = data.get("joints")
    if not isinstance(raw, list) or not raw:
        raise TemplateError(f"template {name!r}: 'joints' must be a non-empty list")
    joints = [_parse_joint(item, i, name) for i, item in enumerate(raw)]
    ordered = _validated_order(joints, name)
    _check_mirrors(ordered, name)
    description = data.get("description", "")
    if not isinstance(description, str):
        raise TemplateError(f"template {name!r}: 'description' must be a string")
    return Template(name, tuple(ordered), factor, description, source)


def template_to_json(template: Template) -> dict[str, Any]:
    """The JSON object of a template (``load_template`` reads it back unchanged).

    Parameters
    ----------
    template : Template

    Returns
    -------
    dict
    """
    joints = []
    for joint in template.joints:
        item: dict[str, Any] = {"name": joint.name}
        if joint.parent is not None:
            item["parent"] = joint.parent
            item["offset"] = [round(c, 6) for c in joint.offset]
        if joint.width is not None:
            item["width"] = joint.width
        if joint.limits:
            pairs = {v: list(joint.limits[v]) for v in LIMIT_VIEWS if v in joint.limits}
            same = len(pairs) == 3 and len({tuple(p) for p in pairs.values()}) == 1
            item["limits"] = pairs["side"] if same else pairs
        if joint.mirror:
            item["mirror"] = joint.mirror
        joints.append(item)
    return {
        "version": FORMAT_VERSION,
        "name": template.name,
        "description": template.description,
        "width_factor": template.width_factor,
        "joints": joints,
    }


def _reject_unknown_keys(data: Mapping[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise TemplateError(f"{where}: unknown key(s) {', '.join(map(repr, unknown))}")


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise TemplateError(f"{where} must be a finite number, not {value!r}")
    return float(value)


def _vector(value: Any, where: str) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise TemplateError(f"{where} must be a list of 3 numbers [x, y, z]")
    x, y, z = (_number(c, where) for c in value)
    return (x, y, z)


def _parse_joint(item: Any, position: int, template: str) -> Joint:
    """One joint record, checked field by field (its place in the tree is checked later)."""
    if not isinstance(item, dict):
        raise TemplateError(f"template {template!r}: joints[{position}] must be a JSON object")
    name = item.get("name")
    if not isinstance(name, str) or not name.strip():
        raise TemplateError(f"template {template!r}: joints[{position}] needs a non-empty 'name'")
    where = f"template {template!r}, joint {name!r}"
    _reject_unknown_keys(item, _JOINT_KEYS, where)
    parent = item.get("parent")
    if parent is not None and (not isinstance(parent, str) or not parent):
        raise TemplateError(f"{where}: 'parent' must be a joint name or null")
    offset = _parse_offset(item, where, is_root=parent is None)
    width = item.get("width")
    if width is not None:
        width = _number(width, f"{where}: width")
        if width < 0:
            raise TemplateError(f"{where}: width must be >= 0 (0 hides the bone)")
    mirror = item.get("mirror")
    if mirror is not None and (not isinstance(mirror, str) or mirror == name):
        raise TemplateError(f"{where}: 'mirror' must name another joint")
    limits = _parse_limits(item.get("limits"), where)
    return Joint(name, parent, offset, width, limits, mirror)


def _parse_offset(item: Mapping[str, Any], where: str, *, is_root: bool) -> tuple[float, ...]:
    """The rest offset, given as ``offset`` or as ``direction`` + ``length``."""
    has_offset = "offset" in item
    has_length = "length" in item or "direction" in item
    if is_root:
        if has_length or (has_offset and any(_vector(item["offset"], where))):
            raise TemplateError(f"{where}: the root joint has no bone; remove its offset")
        return (0.0, 0.0, 0.0)
    if has_offset == has_length:
        raise TemplateError(f"{where}: give either 'offset' or 'direction' and 'length'")
    if has_offset:
        offset = _vector(item["offset"], f"{where}: offset")
        length = math.sqrt(sum(c * c for c in offset))
    else:
        direction = _vector(item.get("direction"), f"{where}: direction")
        length = _number(item.get("length"), f"{where}: length")
        norm = math.sqrt(sum(c * c for c in direction))
        if norm == 0:
            raise TemplateError(f"{where}: direction must not be [0, 0, 0]")
        offset = tuple(c / norm * length for c in direction)
    if length <= 1e-9:
        raise TemplateError(
            f"{where}: bone length must be > 0 (got {length:g}); a joint needs an offset "
            "from its parent"
        )
    return offset


def _parse_limits(value: Any, where: str) -> dict[str, tuple[float, float]]:
    if value is None:
        return {}
    if isinstance(value, list):
        pair = _limit_pair(value, where)
        return dict.fromkeys(LIMIT_VIEWS, pair)
    if isinstance(value, dict):
        bad = sorted(set(value) - set(LIMIT_VIEWS))
        if bad:
            raise TemplateError(
                f"{where}: limits for unknown view(s) {', '.join(bad)}; use side, top, front"
            )
        return {view: _limit_pair(value[view], f"{where}, {view}") for view in value}
    raise TemplateError(f"{where}: limits must be [min, max] or {{view: [min, max]}}")


def _limit_pair(value: Any, where: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise TemplateError(f"{where}: limits must be [min, max] in degrees")
    lo, hi = (_number(v, f"{where}: limits") for v in value)
    if not (LIMIT_LOWER[0] <= lo <= LIMIT_LOWER[1] and LIMIT_UPPER[0] <= hi <= LIMIT_UPPER[1]):
        raise TemplateError(
            f"{where}: limits [{lo:g}, {hi:g}] must satisfy -180 <= min <= 0 <= max <= 180 "
            "(the rest pose, 0, must be allowed)"
        )
    return (lo, hi)


def _validated_order(joints: Sequence[Joint], template: str) -> list[Joint]:
    """The joints parents-first (depth-first, file order among siblings), or TemplateError."""
    by_name: dict[str, Joint] = {}
    for joint in joints:
        if joint.name in by_name:
            raise TemplateError(f"template {template!r}: duplicate joint name {joint.name!r}")
        by_name[joint.name] = joint
    roots = [j.name for j in joints if j.parent is None]
    if not roots:
        raise TemplateError(f"template {template!r}: no root joint (one joint needs no parent)")
    if len(roots) > 1:
        raise TemplateError(
            f"template {template!r}: several root joints ({', '.join(roots)}); "
            "exactly one joint may have no parent"
        )
    for joint in joints:
        if joint.parent is not None and joint.parent not in by_name:
            raise TemplateError(
                f"template {template!r}: joint {joint.name!r} has unknown parent {joint.parent!r}"
            )
    children: dict[str, list[str]] = {j.name: [] for j in joints}
    for joint in joints:
        if joint.parent is not None:
            children[joint.parent].append(joint.name)
    order: list[Joint] = []
    stack = [roots[0]]
    while stack:
        name = stack.pop()
        order.append(by_name[name])
        stack.extend(reversed(children[name]))
    if len(order) < len(joints):
        seen = {j.name for j in order}
        loop = _find_cycle(by_name, next(j.name for j in joints if j.name not in seen))
        raise TemplateError(
            f"template {template!r}: the parents form a cycle ({' -> '.join(loop)})"
        )
    return order


def _find_cycle(by_name: Mapping[str, Joint], start: str) -> list[str]:
    path = [start]
    while True:
        parent = by_name[path[-1]].parent
        assert parent is not None  # joints off the root's tree all have parents
        if parent in path:
            return [*path[path.index(parent) :], parent]
        path.append(parent)


def _check_mirrors(joints: Sequence[Joint], template: str) -> None:
    """Mirror partners exist, agree with each other, and have mirrored offsets."""
    by_name = {j.name: j for j in joints}
    for joint in joints:
        if joint.mirror is None:
            continue
        where = f"template {template!r}, joint {joint.name!r}"
        partner = by_name.get(joint.mirror)
        if partner is None:
            raise TemplateError(f"{where}: mirror partner {joint.mirror!r} does not exist")
        if partner.mirror not in (None, joint.name):
            raise TemplateError(
                f"{where}: mirror partner {partner.name!r} names {partner.mirror!r} instead"
            )
        x, y, z = joint.offset
        px, py, pz = partner.offset
        scale = max(1.0, joint.length)
        if max(abs(x - px), abs(y - py), abs(z + pz)) > 1e-6 * scale:
            raise TemplateError(
                f"{where}: offset {list(joint.offset)} is not the mirror (z negated) of "
                f"{partner.name!r}'s {list(partner.offset)}"
            )
