"""BVH motion capture files of the fitted skeleton, for Blender, Maya, MotionBuilder, Unity.

Hierarchy: the template, root first, each joint's OFFSET its rest offset from its parent
in template units times ``scale`` (1.0: the built-in templates are in metres; Blender's
importer takes a scale of its own). Leaves end in an ``End Site`` a quarter of their own
bone further on (BVH needs a tip to draw a bone; it moves nothing). Channels: the root has
``Xposition Yposition Zposition Zrotation Xrotation Yrotation``, every other joint
``Zrotation Xrotation Yrotation``: intrinsic Z, then X, then Y, so a joint's local
rotation matrix is ``Rz Rx Ry`` (the usual order of BVH files), in degrees.

Motion: one frame per cycle frame at the project's frame rate (``compose.view_motion``
for one view, the planar motion; ``compose.linked_motion`` for two linked views, the
composed 3-D motion). The root's translation follows the sprite anchor path: the sprites
pin the root (the fit's placement) in every frame, so the root moves where the fit puts
it relative to the ground contact of its silhouette (the mask's bottom, at its column
centroid), in template units: it bobs and sways over the feet, as the sprites do. It is
taken from the first view whose picture plane holds the vertical; a motion with none (a
view from above only) has no bob. On top of that the root walks on: ``compose_travel``
moves it forward along its heading by the speed its feet show in contact (or a stride of
the template's size per cycle), so an importer sees the animal travel, not tread in place.
"""

from __future__ import annotations

import re

import numpy as np
from scipy.spatial.transform import Rotation

from herdstudio.core.animate.sprites import ground_anchor
from herdstudio.core.errors import ExportError, FitError, LinkError, TemplateError
from herdstudio.core.pose.compose import Motion, linked_motion, view_motion
from herdstudio.core.pose.compose_travel import travel
from herdstudio.core.pose.skeleton import Template
from herdstudio.core.pose.view_axes import view_basis
from herdstudio.core.project.model import Project

ROOT_CHANNELS = "Xposition Yposition Zposition Zrotation Xrotation Yrotation"
JOINT_CHANNELS = "Zrotation Xrotation Yrotation"
EULER_ORDER = "ZXY"  # scipy: upper case = intrinsic, matrix Rz @ Rx @ Ry
END_SITE_SHARE = 0.25
BVH_FILE = "motion.bvh"
_NO_MOTION = (ExportError, FitError, LinkError, TemplateError)
_BVH_UNSAFE = re.compile(r"[^A-Za-z0-9_.:-]")
_BVH_KEYWORDS = {"HIERARCHY", "ROOT", "JOINT", "END", "SITE", "OFFSET", "CHANNELS", "MOTION"}


def euler_zxy(quaternions: np.ndarray) -> np.ndarray:
    """Intrinsic Z, X, Y angles in degrees of unit quaternions (BVH's channel order).

    Parameters
    ----------
    quaternions : (..., 4) float ndarray
        (w, x, y, z).

    Returns
    -------
    (..., 3) float ndarray
        Degrees.

    Examples
    --------
    A quarter turn about y (up) is all Y:

    >>> half = np.sqrt(0.5)
    >>> (euler_zxy(np.array([half, 0.0, half, 0.0])).round(6) + 0.0).tolist()
    [0.0, 0.0, 90.0]
    """
    q = np.asarray(quaternions, float)
    shape = q.shape[:-1]
    xyzw = q.reshape(-1, 4)[:, [1, 2, 3, 0]]
    return Rotation.from_quat(xyzw).as_euler(EULER_ORDER, degrees=True).reshape(*shape, 3)


def bvh_text(
    template: Template,
    rotations: np.ndarray,
    translations: np.ndarray,
    *,
    fps: float,
    scale: float = 1.0,
) -> str:
    """A BVH file: ``template`` as the hierarchy, local rotations and the root's path.

    Parameters
    ----------
    template : Template
    rotations : (F, J, 4) float ndarray
        Each frame's local joint rotations, (w, x, y, z), in template order.
    translations : (F, 3) float ndarray
        The root's position per frame, metres.
    fps : float
        The frame rate (``Frame Time`` is its inverse).
    scale : float
        Multiplies every offset and translation (BVH units per metre).

    Returns
    -------
    str

    Raises
    ------
    ExportError
        For shapes that do not fit the template, no frames or a frame rate <= 0.
    """
    rotations = np.asarray(rotations, float)
    translations = np.asarray(translations, float) * scale
    frames, joints = rotations.shape[:2]
    if joints != len(template.names) or translations.shape != (frames, 3):
        raise ExportError(
            f"BVH: {joints} joints and {translations.shape} translations do not fit template "
            f"{template.name!r} ({len(template.names)} joints) over {frames} frames"
        )
    if frames == 0 or not fps > 0:
        raise ExportError("BVH: the motion needs at least one frame and a positive frame rate")
    lines = ["HIERARCHY"]
    order: list[int] = []  # joints in the file's depth-first order, as the channels run
    _write_joint(template, 0, 0, (scale, bvh_names(template.names)), lines, order)
    lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {1.0 / fps:.8f}"]
    angles = euler_zxy(rotations[:, order])
    for f in range(frames):
        values = [*translations[f], *angles[f].reshape(-1)]
        lines.append(" ".join(f"{round(v, 6) + 0.0:.6f}" for v in values))
    return "\n".join(lines) + "\n"


def project_motion(project: Project, *, link_current: bool) -> tuple[Motion, list[str]]:
    """The motion to export and notes: two linked views composed, else the first fitted view.

    Parameters
    ----------
    project : Project
        Read only.
    link_current : bool
        The pipeline's answer, ``pipeline.is_current(project, "link")``: a link that is
        not current is left out, with a note.

    Returns
    -------
    tuple of (Motion, list of str)

    Raises
    ------
    ExportError
        No view whose cycle frames all have a fitted skeleton.
    """
    notes: list[str] = []
    link = project.link
    if link is not None and link_current:
        return linked_motion(project), notes
    if link is not None:
        notes.append("BVH: the link is out of date, so the BVH holds one view's planar motion")
    for view_id in project.views:
        try:
            return view_motion(project, view_id), notes
        except _NO_MOTION:
            continue
    raise ExportError("BVH needs a view whose cycle frames all have a fitted skeleton")


def root_path(project: Project, motion: Motion) -> np.ndarray:
    """(L, 3) root positions in template units: the anchor path and the travel (module doc).

    Parameters
    ----------
    project : Project
        Read only: the snapshots' masks and the fits' placements.
    motion : Motion
        The motion the BVH holds (``project_motion``).

    Returns
    -------
    (L, 3) float64 ndarray
        ``anchor_path`` plus ``compose_travel.travel``: frame 0 travels nothing.
    """
    return anchor_path(project, motion) + travel(motion.template, motion.rotations)


def anchor_path(project: Project, motion: Motion) -> np.ndarray:
    """(L, 3) root positions in place, from the sprites' anchor path (see the module doc).

    Parameters
    ----------
    project : Project
        Read only: the snapshots' masks and the fits' placements.
    motion : Motion
        The motion the BVH holds; its first view whose picture holds the vertical is read.

    Returns
    -------
    (L, 3) float64 ndarray
        Template units; zeros when no view of the motion holds the vertical.
    """
    for view_id in motion.views:
        basis = view_basis(project.views[view_id].axis)
        if abs(float(basis.up[1])) < 0.9:
            continue
        offsets = {}
        for a, b, _ in motion.sources[view_id]:
            for sid in (a, b):
                if sid not in offsets:
                    offsets[sid] = _root_offset(project, sid)
        uv = np.array(
            [(1 - t) * offsets[a] + t * offsets[b] for a, b, t in motion.sources[view_id]]
        )
        return uv[:, :1] * basis.right + uv[:, 1:] * basis.up
    return np.zeros((motion.frames, 3))


def project_bvh(
    project: Project, *, link_current: bool, fps: float | None = None, scale: float = 1.0
) -> tuple[str, list[str]]:
    """The project's BVH text and notes (which motion it holds).

    Parameters
    ----------
    project : Project
        Read only.
    link_current : bool
        The pipeline's answer, ``pipeline.is_current(project, "link")``: a link that is
        not current is left out, with a note.
    fps : float, optional
        Frames per second (default: the project's).
    scale : float
        Template units to BVH units.

    Returns
    -------
    tuple of (str, list of str)

    Raises
    ------
    ExportError
        No fitted view (as ``project_motion``), or a motion that does not fit its template.
    """
    motion, notes = project_motion(project, link_current=link_current)
    text = bvh_text(
        motion.template,
        motion.rotations,
        root_path(project, motion),
        fps=project.parameters.fps if fps is None else fps,
        scale=scale,
    )
    kind = "composed 3-D motion of " if len(motion.views) == 2 else "planar motion of "
    notes.append(f"BVH: {kind}{' + '.join(motion.views)}, {motion.frames} frames")
    return text, notes


def _root_offset(project: Project, snapshot_id: str) -> np.ndarray:
    """The fitted root relative to the silhouette's ground contact: (u, v) in template units."""
    snapshot = project.snapshots[snapshot_id]
    placement = project.fits[snapshot_id].placement
    gx, gy = ground_anchor(snapshot.mask)
    x0, y0 = snapshot.bbox[:2]
    gx, gy = gx - 0.5 + x0, gy - 0.5 + y0  # edge to pixel-centre photo coordinates
    scale = float(placement["scale"]) or 1.0
    facing = -1.0 if float(placement.get("flip", 0.0)) else 1.0
    return np.array(
        [facing * (float(placement["tx"]) - gx) / scale, (gy - float(placement["ty"])) / scale]
    )


def bvh_names(names: tuple[str, ...] | list[str]) -> list[str]:
    """Joint names as BVH readers parse them.

    Each becomes one token of ASCII letters, digits and ``_ - . :`` (anything else becomes
    ``_``), never a keyword, each one unique.

    Parameters
    ----------
    names : sequence of str

    Returns
    -------
    list of str

    Examples
    --------
    >>> bvh_names(["left knee", "End", "left knee"])
    ['left_knee', 'End_', 'left_knee_2']
    """
    out: list[str] = []
    for name in names:
        token = _BVH_UNSAFE.sub("_", name.encode("ascii", "replace").decode("ascii")) or "joint"
        if token.upper() in _BVH_KEYWORDS:
            token = f"{token}_"
        unique, n = token, 2
        while unique in out:
            unique, n = f"{token}_{n}", n + 1
        out.append(unique)
    return out


def _write_joint(
    template: Template, index: int, depth: int, scale_names: tuple, lines: list, order: list
) -> None:
    order.append(index)
    pad = "  " * depth
    scale, names = scale_names
    name = names[index]
    offset = template.offsets[index] * scale if index else np.zeros(3)
    lines.append(f"{pad}{'ROOT' if index == 0 else 'JOINT'} {name}")
    lines.append(f"{pad}{{")
    lines.append(f"{pad}  OFFSET {offset[0]:.6f} {offset[1]:.6f} {offset[2]:.6f}")
    channels = ROOT_CHANNELS if index == 0 else JOINT_CHANNELS
    lines.append(f"{pad}  CHANNELS {len(channels.split())} {channels}")
    children = [i for i, p in enumerate(template.parents) if p == index]
    for child in children:
        _write_joint(template, child, depth + 1, scale_names, lines, order)
    if not children:
        tip = template.offsets[index] * scale * END_SITE_SHARE
        lines.append(f"{pad}  End Site")
        lines.append(f"{pad}  {{")
        lines.append(f"{pad}    OFFSET {tip[0]:.6f} {tip[1]:.6f} {tip[2]:.6f}")
        lines.append(f"{pad}  }}")
    lines.append(f"{pad}}}")


def bvh_files(project: Project, *, link_current: bool) -> dict[str, bytes]:
    """``{"motion.bvh": ...}`` for the export folder, or nothing when no view has fits.

    Parameters
    ----------
    project : Project
        Read only.
    link_current : bool
        The pipeline's answer, ``pipeline.is_current(project, "link")``: a link that is
        not current is left out, with a note.

    Returns
    -------
    dict of str to bytes
    """
    try:
        text, _ = project_bvh(project, link_current=link_current)
    except _NO_MOTION:
        return {}
    return {BVH_FILE: text.encode("ascii")}


def bvh_notes(project: Project, *, link_current: bool) -> tuple[str, ...]:
    """What the exported BVH holds, or why there is none (for the export's notes).

    Parameters
    ----------
    project : Project
        Read only.
    link_current : bool
        The pipeline's answer, ``pipeline.is_current(project, "link")``: a link that is
        not current is left out, with a note.

    Returns
    -------
    tuple of str
    """
    try:
        return tuple(project_bvh(project, link_current=link_current)[1])
    except _NO_MOTION as error:
        return (f"no {BVH_FILE}: {error}",)
