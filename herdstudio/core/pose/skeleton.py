"""Template skeletons: a tree of joints at rest (reading and writing them: ``template_json``).

Model space: x points forward (towards the head), y up, z to the animal's right
(right-handed); units are those of the template (the built-ins use metres of a typical
adult). The root (the pelvis) sits at the origin. Every other joint stores its rest offset
from its parent, which fixes the bone from the parent to the joint: that bone is drawn
as an ellipse whose width is the joint's ``width`` (default ``width_factor * length**1.5``,
report §3.2.1; 0 makes an invisible helper bone) and is turned by the *parent's*
rotation, as in BVH: a joint's rotation turns the bones below it.

``limits`` bound a joint's rotation in the projection plane, in degrees, per named view
(``side``, ``top``, ``front``), measured counter-clockwise about the axis pointing
from the animal towards the camera (+z, +y, +x); a plain pair applies to all three, a
view left out is unlimited, and ``[0, 0]`` makes a joint rigid. ``mirror`` names the
joint's left/right partner, whose offset must be this one's with z negated.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from herdstudio.core.errors import TemplateError

LIMIT_VIEWS = ("side", "top", "front")
LIMIT_LOWER = (-180.0, 0.0)
"""The range of a joint's lower limit, degrees (the rest pose, 0, must be allowed)."""
LIMIT_UPPER = (0.0, 180.0)
"""The range of a joint's upper limit, degrees."""


@dataclass(frozen=True, slots=True)
class Joint:
    """One joint of a template and the bone from its parent to it.

    Attributes
    ----------
    name : str
    parent : str or None
        None for the root.
    offset : (float, float, float)
        The rest offset from the parent, model coordinates (x forward, y up, z towards the
        side camera), template units (metres for the built-ins).
    width : float or None
        The drawn bone width; None means the template default
        (``width_factor * length**1.5``).
    limits : mapping of str to (float, float)
        Per view name, (min, max) degrees; a view not listed is unlimited.
    mirror : str or None
        The joint's left/right partner.
    """

    name: str
    parent: str | None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    width: float | None = None
    limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    mirror: str | None = None

    @property
    def length(self) -> float:
        """Length of the bone from the parent to this joint (0 for the root)."""
        return math.sqrt(sum(c * c for c in self.offset))


@dataclass(frozen=True, eq=False)
class Template:
    """A validated template: joints ordered parents-first, the root first.

    Attributes
    ----------
    name : str
    joints : tuple of Joint
    width_factor : float
        Scales the default bone widths.
    description, source : str
        Free text, and where it was loaded from.
    names : tuple of str
        The joints' names, in order.
    parents : (J,) int ndarray
        The index of joint i's parent, -1 for the root.
    offsets : (J, 3) float ndarray
        The rest offsets.
    widths : (J,) float ndarray
        The drawn width of the bone ending at joint i (0 for the root and helper bones).
    """

    name: str
    joints: tuple[Joint, ...]
    width_factor: float = 0.4
    description: str = ""
    source: str = ""
    names: tuple[str, ...] = field(init=False)
    parents: np.ndarray = field(init=False, repr=False)
    offsets: np.ndarray = field(init=False, repr=False)
    widths: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        names = tuple(j.name for j in self.joints)
        index = {n: i for i, n in enumerate(names)}
        parents = np.array([index[j.parent] if j.parent else -1 for j in self.joints], int)
        offsets = np.array([j.offset for j in self.joints], float).reshape(-1, 3)
        lengths = np.linalg.norm(offsets, axis=1)
        widths = np.array(
            [
                0.0
                if j.parent is None
                else (self.width_factor * lengths[i] ** 1.5)
                if j.width is None
                else j.width
                for i, j in enumerate(self.joints)
            ]
        )
        for name, value in (("parents", parents), ("offsets", offsets), ("widths", widths)):
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        object.__setattr__(self, "names", names)

    def index(self, name: str) -> int:
        """Position of a joint by name; TemplateError names the template if unknown.

        Parameters
        ----------
        name : str

        Returns
        -------
        int
            The row of the joint in ``names``, ``parents``, ``offsets`` and ``widths``.

        Raises
        ------
        TemplateError
            No joint of that name.
        """
        try:
            return self.names.index(name)
        except ValueError:
            raise TemplateError(f"template {self.name!r} has no joint {name!r}") from None

    def children(self, name: str) -> tuple[str, ...]:
        """Names of a joint's direct children, in template order.

        Parameters
        ----------
        name : str
            Any name; an unknown one has no children.

        Returns
        -------
        tuple of str
        """
        return tuple(j.name for j in self.joints if j.parent == name)

    @property
    def root(self) -> str:
        """The root joint's name (the first joint)."""
        return self.names[0]
