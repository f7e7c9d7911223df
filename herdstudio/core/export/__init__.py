"""Writing the animation for games and the web: sheets, frames, GIF/APNG, player, poses, Godot, BVH.

Public functions, by module:

- ``bvh.euler_zxy``: (..., 3) intrinsic Z, X, Y angles in degrees of (..., 4) (w, x, y, z)
  quaternions.
- ``bvh.bvh_text``: A BVH file: ``template`` as the hierarchy, (L, J, 4) local rotations, (L, 3)
  root path.
- ``bvh.project_motion``: The motion to export and notes: two linked views composed, else the first
  fitted view.
- ``bvh.root_path``: (L, 3) root positions in template units: the anchor path and the travel
  (module doc).
- ``bvh.anchor_path``: (L, 3) root positions in place, from the sprites' anchor path (see the module
  doc).
- ``bvh.project_bvh``: The project's BVH text and notes (which motion it holds).
- ``bvh.bvh_names``: Joint names as BVH readers parse them: one safe ASCII token each, unique.
- ``bvh.bvh_files``: ``{"motion.bvh": ...}`` for the export folder, or nothing when no view has
  fits.
- ``bvh.bvh_notes``: What the exported BVH holds, or why there is none (for the export's notes).
- ``folder.parse_formats``: Validated format names, in ``FORMATS`` order (``None`` or ``"all"`` =
  all).
- ``folder.export_project``: Write the chosen formats of the project's animation into the folder
  ``out``.
- ``install.install_files``: Write ``files`` into a temporary folder in ``folder``, then swap
  each into place.
- ``link_json.poses_link``: The link: its frame pairs and how it was found (method, shift,
  direction, confidence).
- ``readable.readable_sprites``: One view's sprites trimmed, scaled and padded alike (the anchor
  follows).
- ``frames.file_stems``: A safe, unique file-name stem per view id (letters, digits, ``-`` and
  ``_``).
- ``frames.frame_paths``: ``frames/<stem>_<NN>.png`` per view, NN the cycle index (at least two
  digits).
- ``frames.frame_files``: The PNG bytes of every frame, keyed by relative path.
- ``media.preview_frames``: One period of all views side by side: an RGBA image at each change, its
  ms.
- ``media.rounded_durations``: Durations rounded to multiples of ``unit`` ms, cumulatively (the
  total is kept).
- ``media.encode_gif``: An endlessly looping GIF (frames composited on ``GIF_BACKGROUND``, 10 ms
  units).
- ``media.encode_apng``: An endlessly looping APNG with full alpha (each frame replaces the last).
- ``poses.poses_document``: Per view and frame: each joint's quaternion (w, x, y, z), with template
  and axis.
- ``media.godot_string``: A Godot text-resource string literal (quotes, backslashes, control
  characters escaped).
- ``media.godot_sprite_frames``: A Godot 4 ``SpriteFrames`` resource: one animation per view over
  ``sprites.png``.
- ``player.player_data``: What the page needs: per view its canvas, anchor, frame rects and synced
  sequence.
- ``player.player_html``: The complete page (UTF-8 text).
- ``sheet.plan_tag``: The tag of ``view``: a plain ping-pong where the synced sequence allows, else
  explicit.
- ``sheet.trim_box``: (x, y, w, h) of the pixels with alpha > 0; a 1x1 box for a fully transparent
  image.
- ``sheet.pack_sheet``: Pack every view's sprites (shelf packing, one shelf run per view) into one
  sheet.
- ``sheet.sheet_json``: The Aseprite json-hash document of a packed sheet (see the module
  docstring).
"""

from herdstudio.core.catalog import exports

__getattr__, __dir__, __all__ = exports(__name__, __doc__)
