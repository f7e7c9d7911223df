"""Versions of project.json, and the migrations that bring old documents up to date.

A document is migrated in memory, one version at a time, right after it is read;
nothing on disk changes until the project is saved again (in the current version).

Version 1 (herdstudio 0.0 prototypes) had ``"version": 1``, a ``params`` object,
snapshots with ``view_id``, ``box: {x, y, w, h}``, ``flip`` and ``hidden``, and no
constraints. Its results carried no fingerprint of their inputs, so they cannot be
told fresh from stale: migration drops them and they are recomputed.
Version 2 is described in ``project_schema``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from herdstudio.core.errors import ProjectFormatError, ProjectVersionError

SCHEMA_VERSION = 2
"""The version this herdstudio writes, and the newest it reads."""

OLDEST_VERSION = 1

Document = dict[str, Any]


def document_version(document: Document, file: str) -> int:
    """The schema version of a parsed project.json.

    Parameters
    ----------
    document : dict
        The parsed file.
    file : str
        Its path, for the message.

    Returns
    -------
    int
        Between ``OLDEST_VERSION`` and ``SCHEMA_VERSION``.

    Raises
    ------
    ProjectVersionError
        No version, a version newer than this herdstudio reads, or an unknown older one.
    ProjectFormatError
        A version that is not an integer.
    """
    if "schema_version" in document:
        version, field = document["schema_version"], "schema_version"
    elif "version" in document:
        version, field = document["version"], "version"
    else:
        raise ProjectVersionError(
            "no schema_version: this is not a herdstudio project file", file=file
        )
    if isinstance(version, bool) or not isinstance(version, int):
        raise ProjectFormatError(
            f"must be an integer, got {type(version).__name__}", file=file, field=field
        )
    if version > SCHEMA_VERSION:
        raise ProjectVersionError(
            f"version {version} was written by a newer herdstudio; this herdstudio reads "
            f"versions {OLDEST_VERSION} to {SCHEMA_VERSION}: update herdstudio to open it",
            file=file,
            field=field,
        )
    if version < OLDEST_VERSION:
        raise ProjectVersionError(
            f"unknown version {version} (this herdstudio reads {OLDEST_VERSION} to "
            f"{SCHEMA_VERSION})",
            file=file,
            field=field,
        )
    return version


def _v1_to_v2(document: Document, file: str) -> Document:
    """Rename v1 fields to v2 ones; v1 results are dropped (they have no fingerprints)."""

    def need(value: Any, kind: type, field: str) -> Any:
        if not isinstance(value, kind):
            raise ProjectFormatError(f"must be a {kind.__name__}", file=file, field=field)
        return value

    snapshots = []
    for i, old in enumerate(need(document.get("snapshots", []), list, "snapshots")):
        old = dict(need(old, dict, f"snapshots[{i}]"))
        box = need(old.pop("box", None), dict, f"snapshots[{i}].box")
        new = {
            "id": old.pop("id", None),
            "view": old.pop("view_id", None),
            "mask": old.pop("mask", None),
            "bbox": [box.get("x"), box.get("y"), box.get("w"), box.get("h")],
            "flipped": old.pop("flip", False),
            "excluded": old.pop("hidden", False),
            "name": old.pop("name", ""),
        }
        new.update(old)  # anything unexpected is reported by the v2 validation
        snapshots.append(new)
    return {
        "schema_version": 2,
        "views": document.get("views", []),
        "snapshots": snapshots,
        "parameters": document.get("params", {}),
        "constraints": {},
        "results": {"distances": {}, "cycles": {}, "fits": {}, "link": None},
    }


_MIGRATIONS: dict[int, Callable[[Document, str], Document]] = {1: _v1_to_v2}
"""``_MIGRATIONS[n]`` turns a version-n document into a version n+1 one."""


def migrate_document(document: Document, file: str) -> Document:
    """Bring a parsed project.json to ``SCHEMA_VERSION`` (a new dict; the input is kept).

    Parameters
    ----------
    document : dict
        The parsed file, of any version this herdstudio reads.
    file : str
        Its path, for messages.

    Returns
    -------
    dict
        The document at ``SCHEMA_VERSION``.
    """
    version = document_version(document, file)
    while version < SCHEMA_VERSION:
        document = _MIGRATIONS[version](document, file)
        version += 1
    return document
