"""How far a motion cycle travels: a forward speed from its feet, for a root that walks on.

The fits of a cycle are poses in place: every cut-out is centred on its own animal, so the
photo says nothing about how far the body moved between frames. The feet do: a foot on
the ground stays put while the body passes over it, so relative to the root it moves
backwards at the body's speed. ``forward_speed`` takes the feet (the template's leaves
lowest at rest), marks a foot in contact in the frames where it is within
``CONTACT_SHARE`` of its lowest over the cycle, and takes the median of its backward
movement between consecutive frames in contact along the body's heading (the cycle's
mean direction of the root's forward axis on the ground).

Where the feet show no stance that moves backwards, or one whose stride (the speed times
the cycle's frames) is outside ``STRIDES`` leg lengths (a standing animal, fits too noisy
to tell), the speed comes from the template's size: a stride of ``STRIDE_PER_LEG`` leg
lengths per cycle (Alexander and Jayes, *J. Zool.* 1983: stride / leg length is about
2.3 F^0.3 for a Froude number F, about 1.2 at a slow walk, F = 0.1).
"""

from __future__ import annotations

import numpy as np

from herdstudio.core.pose.quaternions import quat_to_matrix
from herdstudio.core.pose.skeleton import Template

CONTACT_SHARE = 0.25  # of a foot's height range over the cycle, above its lowest
FOOT_SHARE = 0.1  # of the rest skeleton's height: leaves this close to the lowest are feet
STRIDE_PER_LEG = 1.2  # stride / leg length where the feet cannot tell the speed
STRIDES = (0.3, 3.0)  # the strides / leg length the feet may give
MIN_STEPS = 2  # frame-to-frame movements in contact needed to trust the feet


def foot_joints(template: Template) -> list[int]:
    """The template's feet: leaf joints within ``FOOT_SHARE`` of the lowest at rest.

    Parameters
    ----------
    template : Template
        The skeleton (y up).

    Returns
    -------
    list of int
        Joint indices, in template order (empty when no leaf is that low).
    """
    rest = _positions(template, np.tile([1.0, 0.0, 0.0, 0.0], (1, len(template.names), 1)))[0]
    leaves = [i for i in range(len(template.names)) if i not in set(template.parents)]
    height = float(np.ptp(rest[:, 1])) or 1.0
    lowest = float(rest[:, 1].min())
    return [i for i in leaves if rest[i, 1] <= lowest + FOOT_SHARE * height]


def leg_length(template: Template) -> float:
    """How high the root stands above its feet at rest.

    Parameters
    ----------
    template : Template
        The skeleton (y up).

    Returns
    -------
    float
        Template units; 1.0 for a template without feet below the root.
    """
    rest = _positions(template, np.tile([1.0, 0.0, 0.0, 0.0], (1, len(template.names), 1)))[0]
    feet = foot_joints(template)
    drop = float(-rest[feet, 1].mean()) if feet else 0.0
    return drop if drop > 1e-9 else 1.0


def forward_speed(template: Template, rotations: np.ndarray) -> tuple[float, str]:
    """The body's forward speed over a closed cycle, in template units per frame.

    Parameters
    ----------
    template : Template
        The skeleton the rotations are over.
    rotations : (L, J, 4) float ndarray
        Local unit quaternions (w, x, y, z) per frame, the root's first.

    Returns
    -------
    speed : float
        Non-negative, per frame of the cycle.
    source : {"feet", "template"}
        Whether it was read from the feet in contact or from the template's size.
    """
    rotations = np.asarray(rotations, float)
    length = len(rotations)
    positions = _positions(template, rotations)
    heading = heading_direction(rotations)
    steps = []
    for foot in foot_joints(template):
        height = positions[:, foot, 1]
        low, span = float(height.min()), float(np.ptp(height))
        contact = height <= low + CONTACT_SHARE * span
        along = positions[:, foot] @ heading
        for i in range(length):
            k = (i + 1) % length
            if contact[i] and contact[k]:
                steps.append(along[i] - along[k])
    leg = leg_length(template)
    speed = float(np.median(steps)) if len(steps) >= MIN_STEPS else 0.0
    if STRIDES[0] <= speed * length / leg <= STRIDES[1]:
        return speed, "feet"
    return STRIDE_PER_LEG * leg / max(length, 1), "template"


def heading_direction(rotations: np.ndarray) -> np.ndarray:
    """The direction on the ground of the root's mean forward axis over the cycle.

    Parameters
    ----------
    rotations : (L, J, 4) float ndarray
        Local unit quaternions per frame, the root's first.

    Returns
    -------
    (3,) float64 ndarray
        Unit length, y = 0; +x where the mean forward axis is vertical.
    """
    forward = np.array([quat_to_matrix(q)[:, 0] for q in np.asarray(rotations, float)[:, 0]])
    ground = forward.mean(axis=0) * np.array([1.0, 0.0, 1.0])
    norm = float(np.linalg.norm(ground))
    return ground / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])


def travel(template: Template, rotations: np.ndarray) -> np.ndarray:
    """(L, 3) root displacement of each frame: the forward speed along the heading, from 0.

    Parameters
    ----------
    template : Template
        The skeleton the rotations are over.
    rotations : (L, J, 4) float ndarray
        Local unit quaternions per frame, the root's first.

    Returns
    -------
    (L, 3) float64 ndarray
        Frame i is ``i * speed * heading`` (``forward_speed``, ``heading_direction``).
    """
    speed, _ = forward_speed(template, rotations)
    frames = np.arange(len(rotations), dtype=float)[:, None]
    return frames * speed * heading_direction(rotations)[None]


def _positions(template: Template, rotations: np.ndarray) -> np.ndarray:
    """(L, J, 3) joint positions of each frame with the root at the origin, root turned."""
    out = np.zeros((len(rotations), len(template.names), 3))
    for f, frame in enumerate(rotations):
        world = [np.eye(3)] * len(template.names)
        for i, parent in enumerate(template.parents):
            local = quat_to_matrix(frame[i])
            if parent < 0:
                world[i] = local
                continue
            world[i] = world[parent] @ local
            out[f, i] = out[f, parent] + world[parent] @ template.offsets[i]
    return out
