"""Which way each animal faces in a view: the estimate, the user's facings, auto-flip.

``estimate_headings`` measures each snapshot's cues (``facing_cues``) and the pairwise
mirror comparison, and ``facing_vote.combine`` turns them into facings and confidences
(see there). Each snapshot facing the other way from the herd is flipped, so every fit
of the view uses one facing (``view_flip``); a facing the user set is kept.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from herdstudio.core.errors import FitError
from herdstudio.core.pose import facing_cues as cues
from herdstudio.core.pose import fitting
from herdstudio.core.pose.facing_cues import UNKNOWN
from herdstudio.core.pose.facing_text import facing_words
from herdstudio.core.pose.facing_vote import (
    Estimate,
    Facings,
    combine,
    herd_facing,
    relative_groups,
)
from herdstudio.core.pose.kinematics import ViewAxis
from herdstudio.core.pose.posing import view_template
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.pose.template_json import template_to_json
from herdstudio.core.progress import span
from herdstudio.core.project.model import (
    Heading,
    Progress,
    Project,
    Snapshot,
    fingerprint,
    mask_digest,
)


def estimate_headings(
    masks: Sequence[np.ndarray],
    template: Template,
    axis: ViewAxis = "side",
    *,
    rng: int = 0,
    progress: Progress | None = None,
) -> Facings:
    """The facing of each mask as cut from one photo and of the herd, with confidences.

    Parameters
    ----------
    masks : sequence of (H, W) bool ndarray
        The herd's silhouettes as cut.
    template : Template
        The view's template (the quick fits and the profiles).
    axis : ViewAxis
        The view's axis.
    rng : int
        Seed of the quick fits.
    progress : Progress, optional
        Called after every snapshot of each part (the pairwise comparison, then the
        cues) and during each quick fit; it may raise ``Cancelled``.

    Returns
    -------
    Facings
        As ``facing_vote.combine`` makes them.

    Raises
    ------
    FitError
        Without masks, or for an empty one.
    """
    if not masks:
        raise FitError("no silhouettes to estimate a heading from")
    n = len(masks)
    groups, strengths, pairs = relative_groups(masks, progress=span(progress, 0, n, 3 * n))
    reference = cues.template_profiles(template, axis)
    estimates = []
    for i, mask in enumerate(masks):
        part = span(progress, n + 2 * i, n + 2 * i + 2, 3 * n)
        estimates.append(_estimate(mask, template, axis, reference, rng, part))
        estimates[-1] = replace(estimates[-1], relative_group=int(groups[i]))
        estimates[-1] = replace(estimates[-1], relative_strength=float(strengths[i]))
    return combine(estimates, pairs)


def _estimate(
    mask: np.ndarray,
    template: Template,
    axis: ViewAxis,
    reference: np.ndarray,
    rng: int,
    progress: Progress | None,
) -> Estimate:
    """One snapshot's cues (its relative group is filled in by the caller)."""
    symmetry, aspect = cues.mirror_symmetry(mask)
    right, left = (
        fitting.fit_pose(
            template,
            mask,
            axis=axis,
            flip=flip,
            budget=cues.QUICK_BUDGET,
            rng=rng,
            progress=span(progress, k, k + 1, 2),
        ).iou
        for k, flip in enumerate((False, True))
    )
    if progress is not None:
        progress(1, 1)
    silhouette = cues.silhouette_vote(mask, reference)
    length = max(np.ptp(np.nonzero(mask), axis=1)) + 1
    lead = cues.body_lead(mask)
    return Estimate(1, 0.0, float(right - left), silhouette, lead, symmetry, aspect, int(length))


# --- project level ---------------------------------------------------------------------------


def heading_inputs(project: Project, view_id: str) -> str:
    """Fingerprint of what a view's heading estimate depends on: masks, template, axis.

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.

    Returns
    -------
    str
        Changes when a mask, the template, the axis, the seed or the fit budget does.
    """
    view = project.views[view_id]
    axis = view.axis if isinstance(view.axis, str) else [float(c) for c in view.axis]
    masks = [[s.id, mask_digest(s.mask)] for s in project.snapshots_of(view_id)]
    template = template_to_json(view_template(project, view_id))
    # unchanged by issue 19's cues: a saved estimate stays fresh (facings mean the same)
    return fingerprint("heading", masks, axis, template, project.parameters.seed, cues.QUICK_BUDGET)


def compute_heading(project: Project, view_id: str, *, progress: Progress | None = None) -> Heading:
    """The heading estimate of every snapshot of a view (excluded ones too) and the herd's.

    Parameters
    ----------
    project : Project
        Read only.
    view_id : str
        The view.
    progress : Progress, optional
        As in ``estimate_headings``.

    Returns
    -------
    Heading
        A facing the user set (``Heading.manual``) is kept while its mask is unchanged.
    """
    snapshots = project.snapshots_of(view_id)
    view = project.views[view_id]
    found = estimate_headings(
        [s.mask for s in snapshots],
        view_template(project, view_id),
        view.axis,
        rng=project.parameters.seed,
        progress=progress,
    )
    facings = {s.id: f for s, f in zip(snapshots, found.facings, strict=True)}
    confidence = {s.id: c for s, c in zip(snapshots, found.confidence, strict=True)}
    digests = {s.id: mask_digest(s.mask) for s in snapshots}
    previous = project.headings.get(view_id)
    manual = tuple(
        sid
        for sid in (previous.manual if previous is not None else ())
        if sid in digests and previous.digests.get(sid) == digests[sid]
    )
    for sid in manual:
        facings[sid], confidence[sid] = previous.snapshots[sid], 1.0
    herd, herd_confidence = found.herd, found.herd_confidence
    if manual:  # the user's facings count, but never turn the herd round (no mass flips)
        majority, agreement = herd_facing(list(facings.values()), list(confidence.values()))
        herd_confidence = agreement if majority == herd else 0.0
    return Heading(
        view=view_id,
        facing=herd,
        snapshots=facings,
        confidence=confidence,
        digests=digests,
        inputs=heading_inputs(project, view_id),
        herd_confidence=herd_confidence,
        manual=manual,
    )


def wants_flip(heading: Heading, snapshot_id: str) -> bool:
    """Whether a snapshot must be mirrored to face the herd (never for "cannot tell").

    Parameters
    ----------
    heading : Heading
        The view's estimate.
    snapshot_id : str
        One of its snapshots.

    Returns
    -------
    bool
        True when its facing is told and is not the herd's.
    """
    facing = heading.snapshots.get(snapshot_id, UNKNOWN)
    return facing != UNKNOWN and facing != heading.facing


def heading_flips(
    project: Project, heading: Heading, previous: Heading | None = None
) -> dict[str, Snapshot]:
    """The snapshots whose ``flipped`` flag the estimate changes, as new values.

    Parameters
    ----------
    project : Project
        Read only.
    heading : Heading
        The new estimate.
    previous : Heading, optional
        The stored one: a snapshot whose mask and estimate are the same there keeps its
        flag (the user may have overridden it); new or changed ones follow the estimate.

    Returns
    -------
    dict of str to Snapshot
        By id, the snapshots with their new flag.
    """
    out = {}
    for sid, facing in heading.snapshots.items():
        snapshot = project.snapshots.get(sid)
        if snapshot is None:
            continue
        if (
            previous is not None
            and previous.digests.get(sid) == heading.digests.get(sid)
            and previous.snapshots.get(sid) == facing
            and previous.facing == heading.facing
        ):
            continue
        flipped = wants_flip(heading, sid)
        if snapshot.flipped != flipped:
            out[sid] = replace(snapshot, flipped=flipped)
    return out


def apply_heading(project: Project, heading: Heading, previous: Heading | None = None) -> list[str]:
    """Flip the snapshots facing away from the herd (``heading_flips``), store the estimate.

    Parameters
    ----------
    project : Project
        Changed in place: its snapshots' flags and ``headings``.
    heading : Heading
        The new estimate.
    previous : Heading, optional
        The stored one (see ``heading_flips``).

    Returns
    -------
    list of str
        The ids whose flag changed.
    """
    flips = heading_flips(project, heading, previous)
    project.snapshots.update(flips)
    project.headings[heading.view] = heading
    return list(flips)


def set_facing(project: Project, snapshot_id: str, facing: str) -> tuple[Heading, Snapshot]:
    """The view's heading with the user's facing of one snapshot, and its flip.

    Parameters
    ----------
    project : Project
        Read only.
    snapshot_id : str
        The snapshot.
    facing : str
        "left", "right" or ``UNKNOWN``, as the user sees it in the photo.

    Returns
    -------
    tuple of (Heading, Snapshot)
        The heading with that facing kept on refreshes (confidence 1), and the snapshot
        flipped, or not, to face the herd.

    Raises
    ------
    FitError
        If the view has no heading estimate yet.
    """
    snapshot = project.snapshots[snapshot_id]
    old = project.headings.get(snapshot.view)
    if old is None:
        raise FitError(f"view {snapshot.view!r} has no heading estimate yet: order it first")
    facings = {**old.snapshots, snapshot_id: facing}
    confidence = {**old.confidence, snapshot_id: 1.0}
    manual = tuple(sorted({*old.manual, snapshot_id}))
    new = replace(old, snapshots=facings, confidence=confidence, manual=manual)
    return new, replace(snapshot, flipped=wants_flip(new, snapshot_id))


def snapshot_heading(project: Project, snapshot_id: str) -> str:
    """How a snapshot's facing reads for the user.

    Parameters
    ----------
    project : Project
        Read only.
    snapshot_id : str
        The snapshot.

    Returns
    -------
    str
        ``"right"``/``"left"``/``"cannot tell"`` (estimated, in the photo), with
        ``" (flipped)"`` when it is mirrored to face the herd and ``", set by hand"``
        for the user's; ``""`` if not estimated.
    """
    text = facing_words(project, snapshot_id)
    if not text:
        return ""
    heading = project.headings[project.snapshots[snapshot_id].view]
    manual = ", set by hand" if snapshot_id in heading.manual else ""
    return text + (" (flipped)" if project.snapshots[snapshot_id].flipped else "") + manual
