"""Typed reads from a parsed project.json, for the schema: each failure is a
``ProjectError`` naming the file and the field (``snapshots[3].bbox``).
"""

from __future__ import annotations

import math
import re
import unicodedata
from collections.abc import Mapping
from typing import Any, NoReturn

from herdstudio.core.errors import ProjectFormatError, ProjectReferenceError
from herdstudio.core.project.model import NAMED_AXES, ViewAxis

ID_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")
"""View and snapshot ids: they appear in file names, so letters, digits, ``_`` and ``-``."""


def is_template_path(template: str) -> bool:
    """Whether a view's template names a JSON file rather than a built-in template.

    Parameters
    ----------
    template : str
        A view's ``template`` value.

    Returns
    -------
    bool

    Examples
    --------
    >>> is_template_path("quadruped"), is_template_path("templates/horse_ear.json")
    (False, True)
    """
    return template.endswith(".json") or "/" in template or "\\" in template


MAX_TEMPLATE_JOINTS = 256
"""Most joints a skeleton template may have (the built-in ones have 20 to 30)."""


MAX_NAME_LENGTH = 64
"""Longest joint or template name (names go into BVH, JSON, Godot and the player)."""


def name_problem(name: Any) -> str | None:
    """Why a joint or template name is unusable in an output file, or None.

    Unusable: empty, too long, or holding control characters such as a newline that would
    forge a line.

    Parameters
    ----------
    name : Any
        The stored name (anything but a non-empty str is refused).

    Returns
    -------
    str or None
        The problem, worded to follow "name X ...", or None.

    Examples
    --------
    >>> name_problem("left knee") is None, name_problem("knee\\nMOTION")
    (True, 'holds a control character (a newline, a tab, ...)')
    """
    if not isinstance(name, str) or not name.strip():
        return "must be a non-empty text"
    if len(name) > MAX_NAME_LENGTH:
        return f"is {len(name)} characters long, at most {MAX_NAME_LENGTH}"
    if any(unicodedata.category(c) in ("Cc", "Cf", "Cs", "Zl", "Zp") for c in name):
        return "holds a control character (a newline, a tab, ...)"
    return None


def template_problem(data: Any) -> str | None:
    """Why parsed template JSON is refused before fitting, or None.

    Refused: not an object, too many joints, a name no output format can hold.

    Parameters
    ----------
    data : Any
        The parsed template file.

    Returns
    -------
    str or None
        The problem, worded to follow "the template ...", or None.
    """
    if not isinstance(data, dict):
        return "must hold a JSON object (a skeleton template)"
    joints = data.get("joints")
    if isinstance(joints, list) and len(joints) > MAX_TEMPLATE_JOINTS:
        return (
            f"has {len(joints)} joints; herdstudio fits templates of at most {MAX_TEMPLATE_JOINTS}"
        )
    if "name" in data and name_problem(data["name"]):
        return f"has a name {data['name']!r} that {name_problem(data['name'])}"
    for joint in joints if isinstance(joints, list) else ():
        if isinstance(joint, dict) and "name" in joint and name_problem(joint["name"]):
            return f"has a joint name {joint['name']!r} that {name_problem(joint['name'])}"
    return None


def parse_axis(value: Any) -> ViewAxis:
    """A view axis from a name, a 3-sequence or an ``"x,y,z"`` string.

    Parameters
    ----------
    value : str or sequence of 3 numbers
        ``"side"``, ``"top"``... (``NAMED_AXES``), ``"0,0,1"`` or ``(0, 0, 1)``.

    Returns
    -------
    ViewAxis
        The name, or a tuple of 3 finite floats, not all zero.

    Raises
    ------
    ValueError
        For an unknown name, a wrong count, booleans, non-finite or all-zero numbers.

    Examples
    --------
    >>> parse_axis("1, 0, 0")
    (1.0, 0.0, 0.0)
    """
    if isinstance(value, str) and "," in value:
        value = value.split(",")
    if isinstance(value, str):
        if value not in NAMED_AXES:
            raise ValueError(f"unknown axis {value!r}: use {', '.join(NAMED_AXES)} or x,y,z")
        return value
    try:
        vector = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"an axis must be a name or 3 numbers, got {value!r}") from None
    if any(isinstance(v, bool) for v in value) or len(vector) != 3:
        raise ValueError(f"an axis must be a name or 3 numbers, got {value!r}")
    if not all(math.isfinite(v) for v in vector) or not any(vector):
        raise ValueError(f"an axis vector must be finite and non-zero, got {vector}")
    return vector


class Checker:
    """Typed reads from a parsed document; each failure names the file and the field.

    Parameters
    ----------
    file : str
        The document's path, for messages.
    """

    def __init__(self, file: str):
        self.file = file

    def fail(self, field: str, message: str, kind: type = ProjectFormatError) -> NoReturn:
        raise kind(message, file=self.file, field=field)

    def as_obj(self, value: Any, field: str, required: tuple = (), optional: tuple = ()) -> dict:
        if not isinstance(value, dict):
            self.fail(field, f"must be an object, got {_kind(value)}")
        for key in required:
            if key not in value:
                self.fail(f"{field}.{key}" if field else key, "is missing")
        unknown = sorted(set(value) - set(required) - set(optional))
        if unknown:
            self.fail(field or "(top level)", f"unknown key(s) {', '.join(unknown)}")
        return value

    def as_list(self, value: Any, field: str, length: int | None = None) -> list:
        if not isinstance(value, list):
            self.fail(field, f"must be a list, got {_kind(value)}")
        if length is not None and len(value) != length:
            self.fail(field, f"must have {length} items, got {len(value)}")
        return value

    def as_str(self, value: Any, field: str, *, empty: bool = False) -> str:
        if not isinstance(value, str):
            self.fail(field, f"must be a string, got {_kind(value)}")
        if not empty and not value:
            self.fail(field, "must not be empty")
        if not _valid_unicode(value):
            self.fail(field, f"{value!r} is not valid Unicode text (a lone surrogate)")
        return value

    def as_id(self, value: Any, field: str) -> str:
        value = self.as_str(value, field)
        if not ID_PATTERN.fullmatch(value):
            self.fail(field, f"{value!r} is not a valid id (letters, digits, _ and -, max 64)")
        return value

    def as_bool(self, value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            self.fail(field, f"must be true or false, got {_kind(value)}")
        return value

    def as_int(self, value: Any, field: str, low: float = -math.inf, high: float = math.inf) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(field, f"must be an integer, got {_kind(value)}")
        if not low <= value <= high:
            self.fail(field, f"{value} is out of range [{low}, {high}]")
        return value

    def as_float(
        self, value: Any, field: str, low: float = -math.inf, high: float = math.inf
    ) -> float:
        if isinstance(value, str) and value in ("inf", "-inf", "nan"):
            number = float(value)
        elif isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(field, f"must be a number, got {_kind(value)}")
        else:
            number = float(value)
        if not math.isnan(number) and not low <= number <= high:
            self.fail(field, f"{number} is out of range [{low}, {high}]")
        return number

    def as_map(self, value: Any, field: str) -> dict:
        """An object with free keys (ids), checked only to be an object."""
        return self.as_obj(value, field, optional=tuple(value) if isinstance(value, dict) else ())

    def known(self, value: str, field: str, ids: Mapping, what: str) -> str:
        if value not in ids:
            self.fail(
                field, f"refers to {what} {value!r}, which does not exist", ProjectReferenceError
            )
        return value

    def unique(self, values: list, field: str) -> None:
        seen: set = set()
        for i, value in enumerate(values):
            if value in seen:
                self.fail(f"{field}[{i}]", f"duplicate id {value!r}", ProjectReferenceError)
            seen.add(value)


def _valid_unicode(text: str) -> bool:
    """Whether ``text`` can be written as UTF-8 (JSON allows lone surrogates; files do not)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _kind(value: Any) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean"}.get(
        type(value), "null" if value is None else type(value).__name__
    )
