"""From fitted snapshots to a playable animation: sprites, playback timing, morphs and in-betweens.

Public functions, by module:

- ``alignment.silhouette_trunk``: The trunk of a silhouette: the largest piece left after opening
  off the limbs.
- ``alignment.body_anchors``: The alignment point of each frame: fitted root where good, trunk
  otherwise.
- ``alignment.leg_joints``: The top joints of the legs (mirrored, hanging from the trunk, three
  joints or more).
- ``alignment.fit_body_centre``: Mean of the joints the limbs hang from (hips and shoulders).
- ``alignment.fit_root``: The fitted root in photo edge coordinates.
- ``canvas.cut_out``: A snapshot's cut-out: the photo cropped around it with a margin, the mask
  as alpha, mirrored if flipped.
- ``canvas.size_factors``: Per-frame factors bringing each animal to the cycle's median size.
- ``canvas.layout``: Overall scale, canvas (w, h) and common anchor so every scaled frame fits.
- ``canvas.place``: Scale a cut-out about its anchor onto the canvas anchor; feather the alpha.
- ``canvas.feather_alpha``: Soften a [0, 1] alpha inward: a linear ramp over ``2 * feather``
  pixels inside the edge.
- ``inbetweens.with_inbetweens``: Sprite sets with ``count`` in-betweens per step, and the matching
  playback.
- ``inbetweens.dense_holds``: The holds of a track's frames once ``count`` in-betweens follow each
  frame.
- ``morph.cross_dissolve``: ``(1 - t) * a + t * b`` on premultiplied RGBA; ``t`` in [0, 1].
- ``morph.align_cyclic``: ``points_b`` rolled so that point i matches point i of ``points_a`` best.
- ``morph.inbetween``: One in-between of two sprites by ``"dissolve"`` or ``"morph"`` (set up each
  call;
- ``viewmix.mix_weight``: Weight of the second view: 0 near the first axis, 1 near the second,
  smoothstep between.
- ``viewmix.axis_vector``: Unit animal-to-camera direction of a named or custom axis
  (``view_axes``' convention).
- ``viewmix.axis_angle``: Degrees between the first two axes (0 with fewer than two).
- ``viewmix.view_mix``: Weights of the first two views at an angle from the first view's axis.
- ``tracks.sync_from_link``: Per-view ``Sync`` from a link between two views (others start at 0).
- ``tracks.played_sequence``: A sequence as a synced view plays it, from its start and direction.
- ``tracks.check_holds``: Refuse a track whose holds are not one positive number per frame.
- ``timeline.step_starts``: Where each played step starts, in frame steps, with the period's length
  last.
- ``timeline.step_at``: The step shown some frame steps into the period, and its blend.
- ``timeline.step_durations_ms``: Whole-millisecond durations of the steps, rounded cumulatively.
- ``playback.replace_sync``: A copy of ``playback`` with one view's sync changed (e.g. a manual
  phase nudge).
- ``sprite_set.view_order``: The frames of a view: its cycle's order and kind, else its snapshots in
  project order.
- ``sprite_set.sprites_inputs``: The fingerprint of what ``build_sprites`` would build for this
  view.
- ``sprites.build_sprites``: The sprites of one view in cycle order (see the module docstring).
- ``sprite_set.canvas_placement``: A fit's placement on a sprite's canvas, for the overlay.
- ``sprites.ground_anchor``: The ground contact of a mask: its column centroid at the bottom edge
  of the mask.
- ``tone.opaque_lab``: CIELAB (L* 0-100, a*, b*) of a sprite's opaque pixels.
- ``tone.coat_of``: A frame's colour quantiles (a*, b* at one lightness), mean and lightness
  spread.
- ``tone.exposure_free``: Lab with a* and b* brought to L* 50 (unchanged by the light on an
  animal).
- ``tone.coat_distances``: The largest chroma and lightness earth-mover's distance between two
  coats.
- ``tone.coats_alike``: True when no two frames' coats differ (then matching evens the light).
- ``tone.match_cycle_colors``: Bring each sprite's lightness to the cycle's where the coats are
  alike; hue kept.
- ``tone.color_change``: CIELAB ΔE of the mean colours and of the histograms of two sprites.
- ``sprites.build_all_sprites``: ``build_sprites`` for every view that has frames, keyed by view
  id.
"""

from herdstudio.core.catalog import exports

__getattr__, __dir__, __all__ = exports(__name__, __doc__)
