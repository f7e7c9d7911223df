"""Where each frame's body is: the point sprites are aligned on, and the body's length.

Sprites are aligned by the body, not by the bounding box (which moves with every leg,
ear and trunk swing). Two measures of the body per frame:

- the *silhouette trunk*: the mask opened with a disk of 60% of its largest inscribed
  radius (legs, neck, tail and trunk are thinner than that and vanish), largest piece
  kept; its centroid and its length along x (side views: the body's long axis);
- the *fitted trunk*: the mean of the fitted joints where the legs attach (hips and
  shoulders; ``fit_body_centre``), where the fit is good. Not the root: a root at the
  pelvis would pull every smaller animal's body off to one side.

The fits are trusted for a view when they are consistent: the offsets from silhouette
trunk to fitted trunk (in trunk lengths) of the good fits (IoU >= ``GOOD_FIT``) agree
within ``FIT_CONSISTENCY`` (median deviation). Then each good fit anchors on its fitted
trunk and every other frame on its silhouette trunk shifted by the herd's median offset,
so switching between the measures makes no jump. Otherwise (rough 50-pixel COCO
polygons, birds) every frame anchors on its silhouette trunk. A frame is *doubtful*
when its trunk is hard to find (a small share of the mask) or its fit is far
(``MAX_DISAGREEMENT``) from where the trunk puts it; the reasons, in words, are shown
in the filmstrip.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from herdstudio.core.pose.skeleton import Template
from herdstudio.core.project.model import Fit

GOOD_FIT = 0.6
OPEN_SHARE = 0.6  # opening radius as a share of the largest inscribed radius
MIN_TRUNK_SHARE = 0.25  # a trunk under this share of the mask's area is doubtful
FIT_CONSISTENCY = 0.03  # fits are used when their trunk-to-fit offsets agree this well
MAX_DEV = 0.15  # a fit whose offset is this far (trunk lengths) from the herd's: fallback
MAX_DISAGREEMENT = 0.3  # this far: the frame's alignment is doubtful


@dataclass(frozen=True, slots=True)
class Trunk:
    """The silhouette trunk of one mask.

    Attributes
    ----------
    centre : (float, float)
        (x, y) in mask edge coordinates.
    length, height : float
        Its extent along x and y, pixels.
    share : float
        Its share of the mask's area (0 when no trunk was found).
    """

    centre: tuple[float, float]
    length: float
    height: float
    share: float


@dataclass(frozen=True, slots=True)
class BodyAnchor:
    """One frame's alignment point and where it came from.

    Attributes
    ----------
    anchor : (float, float)
        Mask edge coordinates, oriented as the mask given.
    length : float
        The body length, pixels.
    source : str
        ``"fit"`` or ``"silhouette"``.
    doubtful : str
        Why the point is doubtful, in words; "" when it is not.
    """

    anchor: tuple[float, float]
    length: float
    source: str  # "fit" or "silhouette"
    doubtful: str


def silhouette_trunk(mask: np.ndarray) -> Trunk:
    """The trunk of a silhouette: the largest piece left after opening off the limbs.

    Parameters
    ----------
    mask : (H, W) bool ndarray

    Returns
    -------
    Trunk
        The whole mask's extent (share 0) when opening leaves nothing; the mask's centre
        for an empty mask.
    """
    mask = np.asarray(mask, bool)
    area = int(mask.sum())
    if area == 0:
        h, w = mask.shape
        return Trunk((w / 2.0, h / 2.0), float(w), float(h), 0.0)
    padded = np.pad(mask, 2).astype(np.uint8)
    radius = float(cv2.distanceTransform(padded, cv2.DIST_L2, 5).max())
    k = max(1, int(round(OPEN_SHARE * radius)))
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * k + 1, 2 * k + 1))
    opened = cv2.morphologyEx(padded, cv2.MORPH_OPEN, disk)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(opened, connectivity=8)
    if count <= 1:
        ys, xs = np.nonzero(mask)
        return Trunk(
            (float(xs.mean()) + 0.5, float(ys.mean()) + 0.5),
            float(xs.max() - xs.min() + 1),
            float(ys.max() - ys.min() + 1),
            0.0,
        )
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    cx, cy = centroids[best]
    return Trunk(
        (float(cx) - 2 + 0.5, float(cy) - 2 + 0.5),
        float(stats[best, cv2.CC_STAT_WIDTH]),
        float(stats[best, cv2.CC_STAT_HEIGHT]),
        float(stats[best, cv2.CC_STAT_AREA]) / area,
    )


def body_anchors(
    masks: Sequence[np.ndarray], roots: Sequence[tuple[float, float] | None], ious: Sequence[float]
) -> list[BodyAnchor]:
    """The alignment point of each frame (see the module docstring).

    Parameters
    ----------
    masks : sequence of (H_i, W_i) bool ndarray
        Oriented the way the frames are shown (all facing one way).
    roots : sequence of (float, float) or None
        The fitted trunk centre of each, in the same mask edge coordinates; None without a
        fit.
    ious : sequence of float
        Each fit's IoU (ignored without a root).

    Returns
    -------
    list of BodyAnchor
        One per mask: the fitted root where the fits agree with the silhouettes, else the
        trunk moved by the herd's median fit offset.
    """
    trunks = [silhouette_trunk(m) for m in masks]
    lengths = [max(t.length, 1.0) for t in trunks]
    offsets = [
        None if r is None else ((r[0] - t.centre[0]) / n, (r[1] - t.centre[1]) / n)
        for r, t, n in zip(roots, trunks, lengths, strict=True)
    ]
    good = [
        o is not None and iou >= GOOD_FIT and t.share > 0
        for o, iou, t in zip(offsets, ious, trunks, strict=True)
    ]
    known = [o for o, g in zip(offsets, good, strict=True) if g and o is not None]
    offset = np.median(known, axis=0) if known else np.zeros(2)
    devs = [None if o is None else float(np.hypot(*(np.asarray(o) - offset))) for o in offsets]
    good_devs = [d for d, g in zip(devs, good, strict=True) if g and d is not None]
    consistent = len(good_devs) >= 2 and float(np.median(good_devs)) <= FIT_CONSISTENCY
    if not consistent:
        offset = np.zeros(2)  # every frame on its silhouette trunk: nothing to calibrate
    out = []
    for root, iou, trunk, length, is_good, dev in zip(
        roots, ious, trunks, lengths, good, devs, strict=True
    ):
        if consistent and is_good and root is not None and dev is not None and dev <= MAX_DEV:
            out.append(BodyAnchor((float(root[0]), float(root[1])), length, "fit", ""))
            continue
        expected = (trunk.centre[0] + offset[0] * length, trunk.centre[1] + offset[1] * length)
        reasons = []
        if dev is not None and dev > MAX_DISAGREEMENT:
            reasons.append("the fit and the silhouette's trunk disagree")
        if trunk.share < MIN_TRUNK_SHARE:
            reasons.append("no clear trunk in the silhouette")
        if reasons and root is not None and not is_good:
            reasons.append(f"fit IoU {iou:.2f} < {GOOD_FIT}")
        out.append(BodyAnchor(expected, length, "silhouette", "; ".join(reasons)))
    return out


def leg_joints(template: Template) -> list[int]:
    """The top joints of the legs.

    Legs are mirrored joints hanging from the unpaired trunk with a chain of at least three
    joints below them (ears and horns, shorter, are not legs).

    Parameters
    ----------
    template : Template

    Returns
    -------
    list of int
        Joint indices.
    """
    joints, parents = template.joints, template.parents

    def depth(j: int) -> int:
        children = [c for c in range(len(joints)) if parents[c] == j]
        return 1 + max((depth(c) for c in children), default=0)

    return [
        j
        for j, joint in enumerate(joints)
        if joint.mirror is not None
        and parents[j] >= 0
        and joints[parents[j]].mirror is None
        and depth(j) >= 3
    ]


def fit_body_centre(template: Template, joints_xy: np.ndarray) -> tuple[float, float]:
    """Mean of the joints the legs hang from (hips and shoulders).

    Falls back to all unpaired joints when the template has no legs.

    Parameters
    ----------
    template : Template
    joints_xy : (J, 2) float ndarray
        The joints as ``posing.skeleton_xy`` gives them.

    Returns
    -------
    (float, float)
    """
    attach = sorted({int(template.parents[j]) for j in leg_joints(template)})
    if not attach:
        attach = [j for j, joint in enumerate(template.joints) if joint.mirror is None]
    centre = np.asarray(joints_xy, float)[attach].mean(axis=0)
    return float(centre[0]), float(centre[1])


def fit_root(fit: Fit | None) -> tuple[float, float] | None:
    """The fitted root in photo edge coordinates (placements are pixel-centre based).

    Parameters
    ----------
    fit : Fit or None

    Returns
    -------
    (float, float) or None
        None without a fit.
    """
    if fit is None:
        return None
    return float(fit.placement["tx"]) + 0.5, float(fit.placement["ty"]) + 0.5
