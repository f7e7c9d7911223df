"""A 3-D motion from the fits of one view, or composed from two linked views.

One view: each frame's fitted pose as it is (rotations about that view's axis only),
over the full cycle (a half cycle mirrored: a..b..a, the ends not repeated).

Two linked views (axes a1 of ``link.views[0]``, a2 of ``link.views[1]``): both full
cycles are resampled (slerp) to the link's common length L and frame i of the first is
paired with frame ``link.pairs[i][1]`` of the second. An in-plane fit turns each joint
about its view axis in the parent joint's frame, so per joint and frame

    q = q1 * q2 = R(a1, t1) R(a2, t2)

(quaternion product: the second view's rotation is applied first, then the first
view's, both about axes fixed in the parent's frame). Assumptions, so a user knows what
the 3-D motion can and cannot be: (1) both views use templates with the same joints (the
first view's template is the skeleton; joints only it has keep the first view's
rotation); (2) each view's fit is a true in-plane rotation about its own axis; (3) the
two rotations are treated as independent, which is exact when one of them is zero and,
for perpendicular axes, off by about t1*t2/2 radians otherwise (the order matters at
second order only); (4) the turn about the third direction a1 x a2 is seen by neither
view and stays zero; (5) foreshortening is not modelled: a view explains a limb swinging
towards it by a turn about its own axis.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from herdstudio.core.errors import LinkError
from herdstudio.core.pose.kinematics import pose_array, quat_multiply
from herdstudio.core.pose.linking import full_cycle, resample_cycle, resample_positions
from herdstudio.core.pose.posing import view_template
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.project.model import Project

FrameSource = tuple[str, str, float]


@dataclass(frozen=True, eq=False)
class Motion:
    """Local joint rotations (L, J, 4) over the template, one row per frame of the cycle.

    ``sources[view][i] = (snapshot_a, snapshot_b, t)``: frame i of ``view`` lies a share t
    of the way from snapshot a to snapshot b of its full cycle (for the root's path).
    """

    template: Template
    rotations: np.ndarray
    views: tuple[str, ...]
    sources: dict[str, tuple[FrameSource, ...]]

    @property
    def frames(self) -> int:
        return len(self.rotations)


def compose_rotations(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Per joint and frame ``q1 * q2`` (the second view's rotation first), unit length."""
    q = quat_multiply(np.asarray(first, float), np.asarray(second, float))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def frame_sources(order: Sequence[str], length: int) -> tuple[FrameSource, ...]:
    """Where each of ``length`` resampled frames falls between two snapshots of ``order``."""
    count = len(order)
    out = []
    for position in resample_positions(count, length):
        i = int(np.floor(position))
        out.append((order[i % count], order[(i + 1) % count], float(position - i)))
    return tuple(out)


def view_motion(project: Project, view_id: str) -> Motion:
    """The planar motion of one view's fitted cycle (full cycle, frames as fitted)."""
    template = view_template(project, view_id)
    order = _full_order(project, view_id)
    rotations = np.array([pose_array(template, project.fits[sid].pose) for sid in order])
    return Motion(template, rotations, (view_id,), {view_id: frame_sources(order, len(order))})


def linked_motion(project: Project) -> Motion:
    """The 3-D motion composed from the project's two linked views (see the module doc)."""
    link = project.link
    if link is None:
        raise LinkError("the project has no link between two views: link them first")
    first, second = link.views
    length = len(link.pairs)
    template = view_template(project, first)
    other = view_template(project, second)
    orders = [_full_order(project, v) for v in (first, second)]
    arrays = [
        resample_cycle(np.array([pose_array(t, project.fits[s].pose) for s in order]), length)
        for t, order in ((template, orders[0]), (other, orders[1]))
    ]
    partner = np.array([k for _, k in link.pairs])
    second_rotations = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (length, len(template.names), 1))
    for j, name in enumerate(template.names):
        if name in other.names:
            second_rotations[:, j] = arrays[1][partner, other.index(name)]
    sources_b = frame_sources(orders[1], length)
    return Motion(
        template,
        compose_rotations(arrays[0], second_rotations),
        (first, second),
        {
            first: frame_sources(orders[0], length),
            second: tuple(sources_b[k] for k in partner),
        },
    )


def _full_order(project: Project, view_id: str) -> list[str]:
    cycle = project.cycles.get(view_id)
    if cycle is None or not cycle.order:
        raise LinkError(f"view {view_id!r} has no motion cycle: order its snapshots first")
    missing = [sid for sid in cycle.order if sid not in project.fits]
    if missing:
        raise LinkError(
            f"view {view_id!r}: snapshot(s) {', '.join(missing)} have no fitted skeleton; "
            "fit them first"
        )
    return full_cycle(cycle.order, cycle.kind)
