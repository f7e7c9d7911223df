"""The per-silhouette cues of which way an animal faces, each a vote in -1..1 (+ = right).

- *fit*: the template fitted facing right and facing left with a small budget; the IoU
  difference, in units of ``FIT_UNIT``;
- *silhouette*: the head/tail asymmetry of the column-mass and top-outline profiles,
  correlated with the same profiles of the template's rest pose drawn facing right;
- *body*: where the upper body sits over the legs. The head and neck stick out beyond the
  legs at the front, the rump ends near the hind legs, so the centroid of the upper 60%
  lies ahead of the centroid of the lowest quarter; this holds for grazing heads, lying
  bodies and perched birds as well as walking side views (82% of 328 Weizmann horses on its
  own, 13 of the 23 labelled COCO animals);
- *symmetry*: how alike a silhouette is to its own mirror image; a tall, mirror-symmetric
  silhouette is an animal seen from the front or from behind, whose facing cannot be told.

The relative cue (pairs of silhouettes compared as cut and mirrored) is in ``relative``.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose import fitting
from herdstudio.core.pose.kinematics import ViewAxis
from herdstudio.core.pose.outline import initial_placement
from herdstudio.core.pose.render import render_skeleton
from herdstudio.core.pose.skeleton import Template

UNKNOWN = "unknown"  # a facing that cannot be told (shown as "cannot tell")
BOX = (48, 32)  # (width, height) every silhouette is scaled to for the mirror comparisons
QUICK_BUDGET = 600  # IoU evaluations per facing for the fit cue
FIT_UNIT = 0.04  # an IoU difference of this much is a vote of tanh(1) = 0.76
BODY_UNIT = 0.08  # an upper-body lead of this share of the width is a vote of 0.76
SYMMETRIC = 0.78  # soft IoU with its own mirror from which a tall silhouette is frontal
CUES = ("fit", "silhouette", "body")
WEIGHTS = np.array([2.0, 1.0, 3.0])  # of the cues in ``CUES`` (COCO 143/312/520/597/154)


def fit_vote(template: Template, mask: np.ndarray, axis: ViewAxis, *, rng: int = 0) -> float:
    """IoU of a quick fit facing right minus one facing left (positive: faces right).

    Parameters
    ----------
    template : Template
    mask : (H, W) bool ndarray
        A cut-out as the photo shows it.
    axis : ViewAxis
    rng : int
        Seeds both fits.

    Returns
    -------
    float
        In [-1, 1].
    """
    right, left = (
        fitting.fit_pose(template, mask, axis=axis, flip=flip, budget=QUICK_BUDGET, rng=rng).iou
        for flip in (False, True)
    )
    return float(right - left)


def silhouette_vote(mask: np.ndarray, reference: np.ndarray) -> float:
    """The mask's head/tail profiles against the template's, facing right minus facing left.

    The correlation with the template's profiles, minus that of the mirrored mask.

    Parameters
    ----------
    mask : (H, W) bool ndarray
        A cut-out as the photo shows it.
    reference : (64,) float ndarray
        ``template_profiles`` of the template.

    Returns
    -------
    float
        Positive: faces right.
    """
    profile = _profiles(np.asarray(mask, bool))
    mirrored = _profiles(np.asarray(mask, bool)[:, ::-1])
    return float(_corr(profile, reference) - _corr(mirrored, reference))


def body_lead(mask: np.ndarray) -> float:
    """How far the upper body's centroid lies right of the legs' (lowest quarter's).

    Parameters
    ----------
    mask : (H, W) bool ndarray
        A cut-out as the photo shows it.

    Returns
    -------
    float
        A share of the silhouette's width; positive: the head end is on the right, 0 when
        either part is empty.
    """
    box = _scaled(mask, 64)
    h, w = box.shape
    cols = np.arange(w, dtype=float)
    upper, legs = box[: max(1, int(0.6 * h))], box[int(0.75 * h) :]
    if not upper.any() or not legs.any():
        return 0.0
    lead = (upper * cols).sum() / upper.sum() - (legs * cols).sum() / legs.sum()
    return float(lead / w)


def mirror_symmetry(mask: np.ndarray) -> tuple[float, float]:
    """How nearly the silhouette is its own mirror image, and how wide it is.

    Parameters
    ----------
    mask : (H, W) bool ndarray
        A cut-out as the photo shows it.

    Returns
    -------
    symmetry : float
        Soft IoU of the silhouette with its mirror image.
    aspect : float
        Width / height of its tight box.
    """
    tight = _tight(np.asarray(mask, bool))
    box = boxed(mask)
    h, w = tight.shape
    return soft_iou(box, box[:, ::-1]), w / h


def cannot_tell(symmetry: float, aspect: float) -> bool:
    """A tall silhouette that is nearly its own mirror image: seen from front or back.

    Parameters
    ----------
    symmetry, aspect : float
        As ``mirror_symmetry`` gives them.

    Returns
    -------
    bool
    """
    return symmetry >= SYMMETRIC and aspect < 1.0


def votes(fit: float, silhouette: float, lead: float) -> np.ndarray:
    """The three cues as votes in -1..1, in the order of ``CUES``.

    Parameters
    ----------
    fit, silhouette, lead : float
        ``fit_vote``, ``silhouette_vote`` and ``body_lead``.

    Returns
    -------
    (3,) float ndarray
    """
    return np.array(
        [np.tanh(fit / FIT_UNIT), float(np.clip(silhouette, -1, 1)), np.tanh(lead / BODY_UNIT)]
    )


def template_profiles(template: Template, axis: ViewAxis) -> np.ndarray:
    """The profiles of the template's rest pose drawn facing right.

    Parameters
    ----------
    template : Template
    axis : ViewAxis

    Returns
    -------
    (64,) float ndarray
        Zeros when the template draws nothing.
    """
    unit = np.zeros((64, 128), bool)
    unit[8:56, 8:120] = True
    placement = initial_placement(unit, template, axis, flip=False)
    drawn = render_skeleton(template, None, axis, placement, unit.shape)
    return _profiles(drawn) if drawn.any() else np.zeros(64)


def boxed_stack(masks: Sequence[np.ndarray]) -> np.ndarray:
    """Every mask ``boxed``, flattened.

    Parameters
    ----------
    masks : sequence of (H_i, W_i) bool ndarray

    Returns
    -------
    (n, 1536) float32 ndarray
        One row of ``BOX``'s 48 x 32 pixels per mask; (0, 1) for none.
    """
    return np.stack([boxed(m).ravel() for m in masks]) if masks else np.zeros((0, 1))


def boxed(mask: np.ndarray) -> np.ndarray:
    """The tight mask scaled to ``BOX`` and blurred a little (soft, for a robust IoU).

    Parameters
    ----------
    mask : (H, W) bool ndarray
        A cut-out as the photo shows it.

    Returns
    -------
    (32, 48) float32 ndarray
        ``BOX`` is (width, height), as OpenCV sizes are.
    """
    box = cv2.resize(
        _tight(np.asarray(mask, bool)).astype(np.float32), BOX, interpolation=cv2.INTER_AREA
    )
    return cv2.GaussianBlur(box, (5, 5), 1.0)


def soft_iou(a: np.ndarray, b: np.ndarray) -> float:
    """The IoU of two soft masks: the sum of their minimum over the sum of their maximum.

    Parameters
    ----------
    a, b : float ndarray
        Of one shape, values in [0, 1].

    Returns
    -------
    float
        0 when both are empty.
    """
    union = np.maximum(a, b).sum()
    return float(np.minimum(a, b).sum() / union) if union > 0 else 0.0


def _scaled(mask: np.ndarray, width: int) -> np.ndarray:
    """The tight mask at ``width`` columns, its aspect kept, as a bool array."""
    box = _tight(np.asarray(mask, bool)).astype(np.float32)
    h, w = box.shape
    size = (width, max(8, round(width * h / max(w, 1))))
    return cv2.resize(box, size, interpolation=cv2.INTER_AREA) > 0.5


def _profiles(mask: np.ndarray) -> np.ndarray:
    """Column mass and top outline over 32 columns of the tight box, each standardised."""
    box = _tight(mask).astype(np.float32)
    h, w = box.shape
    scaled = cv2.resize(box, (32, max(8, round(32 * h / max(w, 1)))), interpolation=cv2.INTER_AREA)
    mass = scaled.sum(axis=0)
    filled = scaled > 0.5
    top = np.where(filled.any(axis=0), np.argmax(filled, axis=0), scaled.shape[0]).astype(float)
    height = scaled.shape[0] - top
    return np.concatenate([_standard(mass), _standard(height)])


def _standard(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)
    spread = v.std()
    return (v - v.mean()) / spread if spread > 1e-9 else np.zeros_like(v)


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.dot(a, b) / len(a)) if len(a) else 0.0


def _tight(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        raise FitError("an empty silhouette has no heading")
    return mask[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]
