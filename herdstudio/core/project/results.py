"""The saved results of a project, each field declared once with how project.json holds it.

``saved(kind, ...)`` gives each field its codec (``result_codec.CODECS``); the schema reads
and writes every result from these fields alone. Every result carries ``inputs``, the
fingerprint of what it was computed from, which ``pipeline.status`` compares.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import MISSING, dataclass, field
from typing import Any, Literal

import numpy as np

CycleKind = Literal["half", "full"]


def frozen_array(array: np.ndarray) -> np.ndarray:
    """A read-only array: ``array`` itself when already read only, else a copy.

    Parameters
    ----------
    array : ndarray
        Any array (or array-like).

    Returns
    -------
    ndarray
        With ``flags.writeable`` False, so a frozen value's array cannot change under it.
    """
    array = np.asarray(array)
    if array.flags.writeable:
        array = array.copy()
        array.flags.writeable = False
    return array


def saved(kind: str, default: Any = MISSING, **options: Any) -> Any:
    """A result field, with how project.json holds it.

    The schema reads and writes each result from these fields alone, so a result's fields
    are declared once, here; ``"key"`` marks the field that is the result's table key.

    Parameters
    ----------
    kind : str
        A codec of ``project.result_codec.CODECS`` (``"ids"``, ``"fraction"``...) or
        ``"key"``.
    default : Any, optional
        The field's default; a field with one is optional in the document.
    **options
        Tune the codec: ``choices``, ``length``, ``unique``, ``each``, ``empty``, ``after``.

    Returns
    -------
    dataclasses.Field
    """
    return field(default=default, metadata={"saved": kind, **options})


@dataclass(frozen=True, slots=True, eq=False)
class Distances:
    """The shape-distance matrix of a view's snapshots.

    Attributes
    ----------
    snapshot_ids : tuple of str
        The row (and column) order.
    matrix : (N, N) float64 ndarray
        Symmetric, non-negative, read only.
    inputs : str
        The fingerprint it was computed from (``ordering.distances_inputs``).
    """

    snapshot_ids: tuple[str, ...] = saved("ids")
    matrix: np.ndarray = saved("matrix")
    inputs: str = saved("text")

    def __post_init__(self) -> None:
        object.__setattr__(self, "snapshot_ids", tuple(self.snapshot_ids))
        object.__setattr__(self, "matrix", frozen_array(np.asarray(self.matrix, np.float64)))


@dataclass(frozen=True, slots=True, eq=False)
class Cycle:
    """A view's motion cycle: snapshot ids in playing order.

    Attributes
    ----------
    view : str
        The view (its key in ``Project.cycles``).
    order : tuple of str
        The snapshot ids in playing order.
    kind : {"half", "full"}
        A half cycle is an open path from one extreme to the other (played back and
        forth); a full cycle is closed (the last frame is followed by the first).
    cost : float
        Eq. 5 of the order.
    terms : mapping of str to float
        The cost's parts ``{"Cs", "Cu", "Cd"}``.
    outliers : tuple of str
        The snapshots left out as outliers (and calves that would break the cycle).
    extremes : (str, str)
        The two extremal snapshots.
    inputs : str
        The fingerprint it was computed from (``ordering.cycle_inputs``).
    """

    view: str = saved("key")
    order: tuple[str, ...] = saved("ids")
    kind: CycleKind = saved("choice", choices=("half", "full"))
    cost: float = saved("number")
    terms: Mapping[str, float] = saved("named_numbers")
    outliers: tuple[str, ...] = saved("ids")
    extremes: tuple[str, str] = saved("ids", length=2, unique=False)
    inputs: str = saved("text")


@dataclass(frozen=True, slots=True, eq=False)
class Fit:
    """A template skeleton fitted to one snapshot.

    Attributes
    ----------
    snapshot_id : str
        The snapshot (its key in ``Project.fits``).
    template : str
        The template's name or project-relative JSON path.
    pose : mapping of str to (w, x, y, z)
        Each joint's local rotation, a unit quaternion.
    placement : mapping of str to float
        The 2-D mapping onto the photo: ``tx``, ``ty``, ``scale`` (pixels) and ``flip``.
    iou : float
        The overlap of the rendered skeleton with the mask, 0..1 (Eq. 6).
    inputs : str
        The fingerprint it was computed from (``posing.fit_inputs``).
    locked : tuple of str
        Joints that keep their rotation when the rest is refitted.
    manual : bool
        A hand edit (hand-kept: never recomputed without being asked).
    """

    snapshot_id: str = saved("key")
    template: str = saved("text")
    pose: Mapping[str, tuple[float, float, float, float]] = saved("pose")
    placement: Mapping[str, float] = saved("placement")
    iou: float = saved("fraction")
    inputs: str = saved("text")
    locked: tuple[str, ...] = saved("texts", ())
    manual: bool = saved("flag", False)


@dataclass(frozen=True, slots=True, eq=False)
class Link:
    """How the cycles of two views play in sync (report §4.1).

    Attributes
    ----------
    views : (str, str)
        The two views.
    shift : int
        The chosen shift, an index of ``costs``.
    reversed : bool
        Whether the second view plays backwards.
    costs : tuple of float
        Eq. 7 for each shift ``s`` (in the chosen direction).
    pairs : tuple of (int, int)
        Frame ``i`` of ``views[0]`` pairs with frame ``pairs[i][1]`` of ``views[1]``, after
        both cycles are made full and resampled to a common length.
    inputs : str
        The fingerprint it was computed from (``link_step.link_inputs``).
    method : {"report", "shared"}
        Eq. 8, or the joint positions both views see.
    costs_forward, costs_reversed : tuple of float
        Both directions' costs (empty in projects saved before they existed).
    confidence : float or None
        How clearly the best shift wins, 0..1 (None: not measured).
    ambiguous : bool
        The shift is a guess.
    """

    views: tuple[str, str] = saved("views")
    shift: int = saved("shift", after=("pairs", "costs"))
    reversed: bool = saved("flag")
    costs: tuple[float, ...] = saved("numbers", empty="a link has a cost per shift")
    pairs: tuple[tuple[int, int], ...] = saved("pairs")
    inputs: str = saved("text")
    method: str = saved("text", "report")
    costs_forward: tuple[float, ...] = saved("numbers", ())
    costs_reversed: tuple[float, ...] = saved("numbers", ())
    confidence: float | None = saved("fraction", None)
    ambiguous: bool = saved("flag", False)


@dataclass(frozen=True, slots=True, eq=False)
class Heading:
    """Which way a view's animals face in the photo, estimated once per set of masks.

    The fits of the view all face ``facing``; a snapshot whose facing is ``"unknown"``
    (seen from the front or behind, or its cues disagree) follows the herd's.

    Attributes
    ----------
    view : str
        The view (its key in ``Project.headings``).
    facing : {"left", "right"}
        The herd's heading (the majority).
    snapshots : mapping of str to {"left", "right", "unknown"}
        Each snapshot's own estimated facing in the photo.
    confidence : mapping of str to float
        How sure each estimate is, 0..1.
    digests : mapping of str to str
        The mask digests the estimate was made from: a snapshot whose digest is unchanged
        keeps the user's flip when the estimate is refreshed.
    inputs : str
        The fingerprint it was computed from (``heading.heading_inputs``).
    herd_confidence : float or None
        Low when the snapshots disagree, 0..1 (None in files saved before it).
    manual : tuple of str
        The snapshots whose facing the user set (kept while their mask is unchanged).
    """

    view: str = saved("key")
    facing: str = saved("choice", choices=("left", "right"))
    snapshots: Mapping[str, str] = saved(
        "by_snapshot", each="choice", choices=("left", "right", "unknown")
    )
    confidence: Mapping[str, float] = saved("by_snapshot", each="fraction")
    digests: Mapping[str, str] = saved("by_snapshot", each="text")
    inputs: str = saved("text")
    herd_confidence: float | None = saved("fraction", None)
    manual: tuple[str, ...] = saved("ids_among", (), among="snapshots")
