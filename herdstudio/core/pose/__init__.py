"""Template skeletons and their fits: kinematics, rendering, fitter, posing, linking, 3-D.

Public functions, by module:

- ``compose.compose_rotations``: Per joint and frame ``q1 * q2`` (the second view's rotation first),
  unit length.
- ``compose.combine_rotations``: Per joint and frame the rotation both views' fits agree on best,
  unit length.
- ``compose.tilt_weights``: (J,) each joint's out-of-plane weight in a view along ``axis``.
- ``compose.frame_sources``: Where each of ``length`` resampled frames falls between two snapshots
  of ``order``.
- ``compose.view_motion``: The planar motion of one view's fitted cycle (full cycle, frames as
  fitted).
- ``compose.linked_motion``: The 3-D motion composed from the project's two linked views (see the
  module doc).
- ``compose_travel.foot_joints``: The template's feet: leaf joints within ``FOOT_SHARE`` of the
  lowest at rest.
- ``compose_travel.leg_length``: How high the root stands above its feet at rest.
- ``compose_travel.forward_speed``: The body's forward speed over a closed cycle, in template units
  per frame.
- ``compose_travel.heading_direction``: (3,) unit direction on the ground of the root's mean forward
  axis.
- ``compose_travel.travel``: (L, 3) root displacement of each frame: the forward speed along the
  heading.
- ``fit.placement.angle_grid``: Deltas for joint j on a ``step``-degree grid over its range (at most
  ``reach`` away).
- ``fit.placement.tip``: The end of the single-child path below ``joint``.
- ``fit.placement.scan_root``: The ``keep`` best whole-body tilts (10-degree grid, at most +-60, >=
  25 apart).
- ``fit.placement.placement_search``: Pattern search over translation, log-scale and the body tilt,
  shrinking steps.
- ``fit.placement.two_link_ik``: Angle changes (dj, dc) of joints j and c putting the tip pe on
  ``target``.
- ``fit.search.search_random``: The report's search: random angles for all joints at once; the best
  IoU is kept.
- ``fit.search.search_default``: Grown start hypotheses, the two best refined, sweeps, a joint
  polish, tilts out of the picture plane, restarts.
- ``fit.search.settle_limbs``: Put back at rest every limb whose fitted pose the silhouette does not
  support.
- ``fit.tilt.tilt_joints``: Active non-root joints whose bones lean out of the picture plane (parent
  first).
- ``fit.tilt.flat_joints``: Active joints (the root too) whose summed child bones lie in the
  picture plane.
- ``fit.tilt.tilt_range``: (lo, hi) of the further tilt of joint j (radians), 0 inside.
- ``fit.tilt.tilted_chain``: The chain whose base is the pose of ``theta`` with joints tilted.
- ``fit.tilt.same_side``: Whether the joints' bones lean to the same side of the picture plane in
  both chains.
- ``fit.tilt.tilt_groups``: The tilting joints as groups {joint: sign}, mirror pairs together.
- ``fitting.fit_pose``: Fit ``template`` to the bool silhouette ``mask`` seen along ``axis``.
- ``fitting.measure_iou``: IoU of the drawn skeleton with ``mask``, at most ``REPORT_SIDE`` pixels a
  side.
- ``fitting.pose_angles``: In-plane angles (degrees, relative to rest) of an in-plane ``pose`` for
  ``axis``.
- ``fitting.angles_pose``: The pose of in-plane angles (degrees, relative to rest; missing joints at
  rest).
- ``facing_cues.fit_vote``: IoU of a quick fit facing right minus one facing left.
- ``facing_cues.silhouette_vote``: Head/tail profile agreement with the template facing right minus
  left.
- ``facing_cues.body_lead``: How far the upper body's centroid lies right of the legs'.
- ``facing_cues.mirror_symmetry``: Soft IoU of a silhouette with its own mirror, and its aspect.
- ``facing_cues.cannot_tell``: Whether a tall, mirror-symmetric silhouette is seen front or back.
- ``facing_cues.votes``: The three cues as votes in -1..1.
- ``facing_cues.template_profiles``: The profiles of the template's rest pose facing right.
- ``facing_cues.boxed_stack``: Every mask scaled to one box and blurred, flattened.
- ``facing_cues.boxed``: The tight mask scaled to one box and blurred a little.
- ``facing_cues.soft_iou``: Soft IoU of two equally sized float masks.
- ``heading.estimate_headings``: The facing of each mask of one photo and of the herd, with
  confidences.
- ``facing_vote.consistency``: How far the snapshots' own evidence agrees with their mirror
  groups.
- ``facing_vote.combine``: Facings, confidences and the herd's facing from the evidence and pairs.
- ``facing_vote.herd_facing``: The confidence-weighted majority and how far the snapshots agree.
- ``facing_vote.relative_groups``: The mirror group (+1/-1) of each mask and how clearly it
  belongs there.
- ``facing_vote.best_facings``: Facings (+1/-1) maximising own evidence plus pairwise mirror
  agreement.
- ``heading.heading_inputs``: Fingerprint of what a view's heading estimate depends on.
- ``heading.compute_heading``: The heading estimate of every snapshot of a view and the herd's.
- ``heading.wants_flip``: Whether a snapshot must be mirrored to face the herd.
- ``heading.heading_flips``: The snapshots whose ``flipped`` flag the estimate changes, as new
  values.
- ``heading.apply_heading``: Flip the snapshots facing away from the herd; the ids changed.
- ``heading.set_facing``: The heading with the user's facing of one snapshot, and its flip.
- ``facing_text.facing_words``: A snapshot's facing in words ("cannot tell").
- ``facing_text.is_uncertain``: Whether a snapshot's facing is "cannot tell" or of low confidence.
- ``heading.snapshot_heading``: How a snapshot's heading reads for the user ("right (flipped)").
- ``facing_text.facing_report``: The view's facings for ``order --json``.
- ``facing_text.facing_lines``: ``info`` / ``order`` lines: the herd's confidence and snapshots to
  check.
- ``facing_text.photo_facing``: Which way the view's skeleton faces over a snapshot in the photo.
- ``facing_text.head_point``: Where the skeleton's head lies on a snapshot's mask as cut.
- ``quaternions.quat_multiply``: Hamilton product a * b (apply b, then a); works on (..., 4) arrays.
- ``quaternions.quat_about``: The unit quaternion turning by ``angle`` radians about the unit vector
  ``axis``.
- ``quaternions.quat_normalize``: q scaled to unit length; ValueError for a zero or non-finite
  quaternion.
- ``quaternions.quat_to_matrix``: The 3x3 rotation matrix of a unit quaternion.
- ``quaternions.twist_angle``: Angle (radians, in (-pi, pi]) of the twist of q about ``axis``
  (swing-twist split).
- ``quaternions.slerp``: Spherical interpolation from a (t=0) to b (t=1) along the shorter arc.
- ``view_axes.view_axis_vector``: The unit view axis of ``"side"``, ``"top"``, ``"front"`` or a
  3-vector.
- ``view_axes.axis_about_vertical``: The horizontal view axis turned ``degrees`` about the vertical
  from the side view.
- ``view_axes.axis_degrees``: The angle about the vertical of a (nearly) horizontal axis, else None.
- ``view_axes.view_basis``: The picture plane (right, up) of a view axis (see the module table).
- ``planar.limit_view``: The named view whose limits apply to ``axis`` (the nearest one) and its
  sign.
- ``planar.joint_limits``: Per-joint (min, max) in-plane angles in radians for a view (+-inf:
  unlimited).
- ``kinematics.pose_array``: (J, 4) unit quaternions in template order; joints missing from ``pose``
  are at rest.
- ``kinematics.global_rotations``: (J, 3, 3) global rotation of every joint (parent's global times
  local).
- ``kinematics.forward_kinematics``: (J, 3) model positions of the joints; the root is at the
  origin.
- ``kinematics.skeleton_2d``: (J, 2) model-2D joint positions: forward kinematics projected along
  ``axis``.
- ``outline.bone_ellipses``: Centres (J, 2), half-axes (J, 2) and angles (J,) of the projected
  bone ellipses.
- ``outline.initial_placement``: A first placement of the (rest) skeleton over a silhouette, from
  bbox and moments.
- ``linking_cycle.mirror_half``: A half cycle a..b made full: a..b followed by the way back, ends
  not repeated.
- ``linking_cycle.full_cycle``: The frames of a full cycle: mirrored when ``kind == "half"``, else
  unchanged.
- ``linking_cycle.resample_positions``: Where each of ``length`` evenly spaced samples falls in a
  closed cycle of ``count``.
- ``linking_cycle.resample_cycle``: A closed cycle of poses (N, J, 4) resampled to (length, J, 4) by
  slerp.
- ``linking_cost.pose_distances``: (La, Lb) matrix of Eq. 8 summed over joints between every pose of
  a and of b.
- ``linking_cost.shift_costs``: Eq. 7 for every shift: (forward, reversed) cost arrays from a square
  distance matrix.
- ``linking_cycle.resample_values``: A closed cycle of values (N, ...) resampled to (length, ...) by
  linear interpolation.
- ``linking_cost.position_distances``: (La, Lb) matrix of mean squared differences of observables
  (L, J) over joints.
- ``linking_cost.link_confidence``: ``1 - best / rival`` in [0, 1] (see ``linking``); 0 when
  nothing tells them apart.
- ``linking_cost.shift_pairs``: Frame pairs (i, k) of a shift: k = (i + shift) mod L, or (shift - i)
  mod L reversed.
- ``linking_cost.pick_shift``: ``link`` set by hand to ``shift`` in a direction: pairs and costs
  follow, confidence None.
- ``linking_shared.compared_direction``: The direction the shared link compares along; None for
  parallel axes.
- ``linking_shared.seen_share``: How much of a unit ``direction`` the view's picture plane shows.
- ``linking_shared.shared_direction``: The unit direction ``a1 x a2`` both views see, or None for
  (nearly) parallel axes.
- ``linking_shared.body_length``: The largest extent of the rest skeleton along x, y or z (the unit
  of observables).
- ``linking_shared.observables``: (N, J) positions of ``joints`` along ``direction`` as the view
  reads them, relative to the root, in body lengths.
- ``linking_shared.bone_observables``: Per bone: the mean position along ``direction`` of the
  silhouette pixels it covers.
- ``linking.link_cycles``: Eq. 7-8 (``method="report"``) on two cycles of poses (N, J, 4) over the
  same J joints.
- ``linking.link_observables``: The shared-observable link (``method="shared"``) of two cycles of
  (N, J) observables.
- ``linking.link_views``: Link two views' fitted cycles by ``method`` (see the module doc) over
  shared joints.
- ``posing.view_template``: The template of a view: a built-in name, or a JSON path relative to the
  project.
- ``posing.photo_placement``: A placement on the snapshot's oriented mask expressed in photo pixels.
- ``posing.mask_placement``: A placement in photo pixels expressed on the snapshot's oriented mask.
- ``posing.fit_inputs``: Fingerprint of what a snapshot's fit depends on: mask, bbox, view,
  template, method.
- ``posing.view_flip``: The one skeleton facing of a view's fits (True: facing left), None when
  unknown.
- ``posing.compute_fit``: Fit the view's template to a snapshot (the project's fit method and seed).
- ``posing.refit``: Refit the unlocked joints of a fit from its current pose (its locked joints
  kept).
- ``hand_edits.set_joint_rotation``: A copy of ``fit`` with one joint's local rotation replaced (a
  hand edit).
- ``hand_edits.drag_joint``: Turn the parent of ``joint`` in the picture plane so that ``joint``
  points at ``xy``.
- ``posing.skeleton_xy``: (J, 2) photo-pixel positions of a fit's joints, in template order (for
  overlays).
- ``posing.bone_outlines``: Photo-pixel outline (16, 2) of every drawn bone ellipse, keyed by its
  joint.
- ``link_step.link_inputs``: Fingerprint of the two linked views' cycles and of the poses of their
  fits.
- ``link_step.compute_link``: Link the cycles of the project's two views through their fits
  (``linking.link_views``).
- ``render.ellipse_polygons``: (N, 16, 2) polygon vertices of N ellipses (centre, (half-length,
  half-width), angle).
- ``render.inset``: Ellipse polygons (pixels) pulled in by half a pixel towards their centres.
- ``render.draw_polygons``: Fill each convex ellipse polygon ((N, K, 2) pixel coordinates) into a
  uint8 canvas.
- ``render.skeleton_polygons``: Model-2D ellipse polygons of the drawn bones, and the joint index of
  each.
- ``render.render_skeleton``: The skeleton drawn as filled bone ellipses: a bool mask of ``shape``
  (H, W).
- ``render.iou``: Intersection over union of two masks of one shape (Eq. 6); 0 if both are empty.
- ``template_json.builtin_templates``: Names of the templates shipped in ``resources/skeletons``,
  sorted.
- ``template_json.load_template``: A built-in template by name (``"horse"``) or a template JSON file
  by path.
- ``template_json.template_from_json``: Validate a template's JSON object and build the Template
  (TemplateError if bad).
- ``template_json.template_to_json``: The JSON object of a template (``load_template`` reads it back
  unchanged).
"""

from herdstudio.core.catalog import exports

__getattr__, __dir__, __all__ = exports(__name__, __doc__)
