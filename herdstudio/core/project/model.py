"""The data types of a herdstudio project, and the conventions every module follows.

Conventions
-----------
============  =========================================  =====================
data          dtype and shape                            names
============  =========================================  =====================
image         uint8 (H, W, 3) RGB or (H, W, 4) RGBA      ``image``
mask          bool (H, W), True = the animal             ``mask``
point set     float64 (N, 2) in (x, y): x right, y down  names end in ``_xy``
bounding box  (x, y, w, h) int pixels in the photo        ``bbox``
quaternion    (w, x, y, z) float, unit length            ``q`` / ``pose``
============  =========================================  =====================

(x, y) matches OpenCV contours and Qt scene coordinates; where a scikit-image routine
wants (row, col), convert inside the function and name the result ``*_rc``.

Values (``View``, ``Snapshot``, results) are frozen: an edit builds a new value with
``dataclasses.replace`` and swaps it in, which makes undo a swap of references. ``Project``
is the one mutable container. Every computed result carries ``inputs``, a fingerprint of
what it was computed from, so that a stale result is recomputed, never silently reused.
The results' types live in ``project.results`` (each field declared once, with how
project.json holds it); they are imported from here like every other project type.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, get_args, get_type_hints

import numpy as np

from herdstudio.core.progress import Progress as Progress  # every stage imports it from here
from herdstudio.core.project.results import (  # the saved results, imported from here too
    Cycle,
    Distances,
    Fit,
    Heading,
    Link,
    frozen_array,
)
from herdstudio.core.project.results import CycleKind as CycleKind
from herdstudio.core.project.results import saved as saved

RngLike = np.random.Generator | int | None

NAMED_AXES = ("side", "top", "front")
ViewAxis = str | tuple[float, float, float]
"""One of ``NAMED_AXES`` or a custom viewing direction as a 3-vector."""


def as_rng(rng: RngLike) -> np.random.Generator:
    """A ``numpy.random.Generator`` from a seed, a generator, or None (fresh entropy).

    Parameters
    ----------
    rng : numpy.random.Generator, int or None
        Returned as is when a generator.

    Returns
    -------
    numpy.random.Generator
    """
    return rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)


@dataclass(frozen=True, slots=True, eq=False)
class View:
    """One source photo of the herd, seen along one axis, fitted with one template.

    Attributes
    ----------
    id : str
    image : str
        A path relative to the project folder (``images/...``); in a project that was never
        saved it may be an absolute path, and saving copies the file in.
    axis : str or (float, float, float)
        The direction from the animal to the camera: a name (``"side"``, ``"top"``...) or a
        vector in model coordinates (``check.parse_axis``).
    template : str
        A built-in template name or a project-relative path to a JSON file.
    """

    id: str
    image: str
    axis: ViewAxis = "side"
    template: str = "quadruped"


@dataclass(frozen=True, slots=True, eq=False)
class Snapshot:
    """One animal cut out of a view's photo.

    Attributes
    ----------
    id : str
    view : str
        The id of its view.
    mask : (h, w) bool ndarray
        Covers exactly ``bbox``, so a 24-megapixel photo with twenty animals does not keep
        twenty photo-sized masks; frozen (read-only).
    bbox : (x, y, w, h) tuple of int
        In photo pixels.
    flipped : bool
        Mirrors the animal horizontally so it faces the herd's heading.
    excluded : bool
        Keeps it out of the ordering without deleting it.
    name : str
        The user's name for it ("" shows the id).
    cut_rect : (x, y, w, h) tuple of int or None
        The rectangle the animal was cut from (clipped to the photo), which the "much
        smaller than the herd" check measures its fill in; None for masks added from files
        or imported (the bbox serves).
    by_hand : bool
        The user corrected the cut by hand (brush, eraser, lasso, polygon): it is locked, so
        a joint cut or a new animal's Accept never changes it.

    Raises
    ------
    ValueError
        For a mask that is not 2-D bool of the bbox's size, or a malformed ``cut_rect``.
    """

    id: str
    view: str
    mask: np.ndarray
    bbox: tuple[int, int, int, int]
    flipped: bool = False
    excluded: bool = False
    name: str = ""
    cut_rect: tuple[int, int, int, int] | None = None
    by_hand: bool = False

    def __post_init__(self) -> None:
        mask = np.asarray(self.mask)
        if mask.ndim != 2 or mask.dtype != bool:
            raise ValueError(f"snapshot {self.id!r}: mask must be a 2-D bool array")
        x, y, w, h = (int(v) for v in self.bbox)
        if mask.shape != (h, w):
            raise ValueError(
                f"snapshot {self.id!r}: mask shape {mask.shape} does not match bbox {w}x{h}"
            )
        object.__setattr__(self, "bbox", (x, y, w, h))
        object.__setattr__(self, "mask", frozen_array(mask))
        if self.cut_rect is not None:
            rect = tuple(int(v) for v in self.cut_rect)
            if len(rect) != 4 or rect[2] < 1 or rect[3] < 1:
                raise ValueError(
                    f"snapshot {self.id!r}: cut_rect {self.cut_rect} is not x, y, w, h"
                )
            object.__setattr__(self, "cut_rect", rect)

    def oriented_mask(self) -> np.ndarray:
        """The mask as the method sees it: mirrored when ``flipped``."""
        return self.mask[:, ::-1] if self.flipped else self.mask


@dataclass(frozen=True, slots=True, eq=False)
class OrderingConstraints:
    """What the user fixed by hand for one view's ordering; the optimizer respects it.

    Attributes
    ----------
    extremes : (str, str) or None
        The two extremal snapshots of a half cycle, forced.
    pinned : tuple of str
        A partial order: these snapshot ids must appear in the cycle, in this relative
        order.
    """

    extremes: tuple[str, str] | None = None
    pinned: tuple[str, ...] = ()


SHAPE_POINTS = 100
"""Contour points sampled per silhouette for its shape contexts."""
LAMBDA1 = 2.5
"""Weight of the unevenness term ``Cu`` in the path cost (report Eq. 5)."""
LAMBDA2 = 0.5
"""Weight of the coverage term ``1 - Cd`` in the path cost (report Eq. 5)."""
OUTLIER_C = 2.0
"""``c`` of the outlier threshold mu + c * sigma on the nearest-neighbour distances."""


@dataclass(frozen=True, slots=True)
class Parameters:
    """Tuning parameters of every step, saved with the project (the defaults are the method's).

    Ranges and choices are in ``PARAMETER_RANGES`` and ``PARAMETER_CHOICES``.

    Attributes
    ----------
    points : int
        Contour points sampled per silhouette for its shape contexts.
    shape_method, shape_cost : str
        The shape-distance implementation and histogram cost.
    rotation_invariant : bool
        Shape contexts measured in each point's tangent frame.
    lambda1, lambda2 : float
        The weights of the unevenness and coverage terms of the path cost (Eq. 5).
    outlier_c : float
        ``c`` of the outlier threshold mu + c * sigma.
    cycle : {"auto", "half", "full"}
        The kind of cycle to look for.
    optimizer : str
        The motion-path search.
    seed : int
        Seeds every random step, so a run is repeatable.
    fit_method : {"default", "random"}
        The skeleton fit's search.
    fps : float
        Frames per second of playback and exports.
    feather : float
        The sprites' inward alpha ramp, output pixels.
    match_colors : bool
        Even out the sprites' lightness where the coats are alike (``tone``).
    auto_heading : bool
        Estimate each snapshot's facing and flip those facing away from the herd.
    normalize_size : bool
        Scale every frame of a cycle to one body size (off: keep the photo's sizes).
    leave_out_partial : bool
        Leave snapshots cut off by the photo's edge out of the ordering.
    leave_out_view_pose : bool
        Leave out front and rear views, lying animals, pieces and calves that would break
        the cycle.
    """

    points: int = SHAPE_POINTS
    shape_method: str = "herdstudio"
    shape_cost: str = "hellinger"  # chosen held-out: benchmarks/bench_ordering_defaults.py
    rotation_invariant: bool = False
    lambda1: float = LAMBDA1
    lambda2: float = LAMBDA2
    outlier_c: float = OUTLIER_C
    cycle: str = "auto"
    optimizer: str = "default"
    seed: int = 0
    fit_method: str = "default"
    fps: float = 12.0
    feather: float = 1.0
    match_colors: bool = True
    auto_heading: bool = True
    normalize_size: bool = True  # one body size per cycle; a saved False is kept
    leave_out_partial: bool = True
    leave_out_view_pose: bool = True  # front/rear views, lying, pieces and breaking calves


PARAMETER_RANGES: dict[str, tuple[float, float]] = {
    "points": (4, 2000),  # shape_context.MAX_POINTS (a test keeps them equal)
    "lambda1": (0.0, 1000.0),
    "lambda2": (0.0, 1000.0),
    "outlier_c": (0.0, 100.0),
    "seed": (0, 2**63 - 1),
    "fps": (0.1, 1000.0),
    "feather": (0.0, 1000.0),
}
"""The closed range of each numeric parameter: the schema, the CLI's argument types, the
GUI's spin boxes and the stages all take it from here."""
PARAMETER_CHOICES: dict[str, tuple[str, ...]] = {
    "shape_method": ("herdstudio", "opencv"),
    "shape_cost": ("euclidean", "chi-square", "hellinger"),
    "optimizer": ("default", "random", "annealing-xu", "exhaustive", "local"),
    "fit_method": ("default", "random"),
    "cycle": ("auto", "half", "full"),
}
"""The values each text parameter may take (the stages' METHODS/COSTS/CYCLES; a test keeps
them equal)."""


_TABLE = {"edit": "table"}
_VALUE = {"edit": "value"}
_RESULT_TABLE = {"edit": "table", "result": True}
_RESULT_VALUE = {"edit": "value", "result": True}


@dataclass(eq=False)
class Project:
    """The one mutable container: views, snapshots, parameters and computed results.

    Dicts keep insertion order, which is the order snapshots are shown in.

    Attributes
    ----------
    views, snapshots : dict of str to View, Snapshot
        By id.
    parameters : Parameters
    constraints : dict of str to OrderingConstraints
        By view id.
    holds : dict of str to float
        How many frame steps a snapshot is shown (``core.project.holds``); 1 when absent.
    distances, cycles, headings : dict of str to Distances, Cycle, Heading
        The results per view id.
    fits : dict of str to Fit
        By snapshot id.
    link : Link or None
        The link of the two views' cycles.
    folder : Path or None
        Where the project was loaded from or last saved to (None if never).
    """

    views: dict[str, View] = field(default_factory=dict, metadata=_TABLE)
    snapshots: dict[str, Snapshot] = field(default_factory=dict, metadata=_TABLE)
    parameters: Parameters = field(default_factory=Parameters, metadata=_VALUE)
    constraints: dict[str, OrderingConstraints] = field(default_factory=dict, metadata=_TABLE)
    holds: dict[str, float] = field(default_factory=dict, metadata=_TABLE)
    distances: dict[str, Distances] = field(default_factory=dict, metadata=_RESULT_TABLE)
    cycles: dict[str, Cycle] = field(default_factory=dict, metadata=_RESULT_TABLE)
    fits: dict[str, Fit] = field(default_factory=dict, metadata=_RESULT_TABLE)
    headings: dict[str, Heading] = field(default_factory=dict, metadata=_RESULT_TABLE)
    link: Link | None = field(default=None, metadata=_RESULT_VALUE)
    folder: Path | None = None

    def detached(self) -> Project:
        """A copy whose tables later edits do not change (the frozen values are shared).

        A background job reads this while the user keeps editing the original, so it
        sees one consistent state; copying the dicts is enough because values are frozen.
        """
        return replace(self, **{name: dict(getattr(self, name)) for name in TABLE_FIELDS})

    def snapshots_of(self, view_id: str, *, include_excluded: bool = True) -> list[Snapshot]:
        """The snapshots cut from one view, in project order."""
        return [
            s
            for s in self.snapshots.values()
            if s.view == view_id and (include_excluded or not s.excluded)
        ]

    def image_path(self, view_id: str) -> Path:
        """Absolute path of a view's photo."""
        path = Path(self.views[view_id].image)
        if path.is_absolute() or self.folder is None:
            return path
        return self.folder / path

    def new_id(self, prefix: str) -> str:
        """An id not yet used by any view or snapshot, like ``prefix`` + a number."""
        used = set(self.views) | set(self.snapshots)
        n = 1
        while f"{prefix}{n:02d}" in used:
            n += 1
        return f"{prefix}{n:02d}"


TABLE_FIELDS = tuple(f.name for f in fields(Project) if f.metadata.get("edit") == "table")
"""The ``Project`` fields that map ids to frozen values (an edit swaps one key)."""
VALUE_FIELDS = tuple(f.name for f in fields(Project) if f.metadata.get("edit") == "value")
"""The ``Project`` fields that hold one frozen value (an edit swaps the whole value)."""
RESULT_FIELDS = tuple(f.name for f in fields(Project) if f.metadata.get("result"))
"""The computed results, each carrying its ``inputs`` fingerprint (saved under ``results``)."""
RESULT_TYPES: dict[str, type] = {
    name: next(a for a in get_args(hint) if a not in (str, type(None)))  # dict[str, X], X | None
    for name, hint in get_type_hints(Project).items()
    if name in RESULT_FIELDS
}
"""The type of each result field's values (``cycles``: ``Cycle``, ``link``: ``Link``)."""


def mask_digest(mask: np.ndarray) -> str:
    """A short content hash of a mask, for result fingerprints.

    Parameters
    ----------
    mask : (H, W) bool ndarray
        Other dtypes are read as bool.

    Returns
    -------
    str
        16 hex digits of the packed bits and the shape.
    """
    mask = np.ascontiguousarray(mask, dtype=bool)
    digest = hashlib.sha1(np.packbits(mask).tobytes())
    digest.update(repr(mask.shape).encode())
    return digest.hexdigest()[:16]


def fingerprint(*parts: Any) -> str:
    """A stable hash of JSON-able parts (strings, numbers, lists, dicts).

    Parameters
    ----------
    *parts : JSON-able
        Anything else is hashed by its ``str``.

    Returns
    -------
    str
        16 hex digits, the same in every run and on every machine.

    Examples
    --------
    >>> fingerprint("cycle", [1, 2]) == fingerprint("cycle", [1, 2])
    True
    >>> fingerprint("cycle", [1, 2]) == fingerprint("cycle", [2, 1])
    False
    """
    text = json.dumps(parts, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:16]
