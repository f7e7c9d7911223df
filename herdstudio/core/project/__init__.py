"""The project in memory and on disk: model, edits, schema, checks, migrations, files, photos,
locks and defensive file reads.

Public functions, by module:

- ``disk.atomic.fsync_folder``: Make a rename inside ``folder`` durable (a no-op where folders
  cannot be opened).
- ``disk.atomic.atomic_write_bytes``: Write ``data`` to ``path`` atomically (temp file in the same
  folder, fsync, replace).
- ``disk.atomic.atomic_copy_file``: Copy the file ``source`` to ``path`` atomically, without holding
  it all in memory.
- ``disk.atomic.atomic_write_text``: Write ``text`` as UTF-8 to ``path`` atomically (newlines are
  written as ``\n``).
- ``disk.atomic.dumps_json``: Readable, diff-friendly JSON: sorted keys, indent 2, trailing newline,
  no NaN.
- ``disk.atomic.finite_json``: ``json.dumps`` for printed output: NaN and infinities become strings.
- ``disk.atomic.atomic_write_json``: Write ``obj`` as JSON (see ``dumps_json``) to ``path``
  atomically.
- ``disk.atomic.encode_png``: PNG bytes of a uint8 image: (H, W) gray, (H, W, 3) RGB or (H, W, 4)
  RGBA.
- ``disk.atomic.atomic_save_png``: Encode ``array`` as PNG in memory (see ``encode_png``) and write
  it atomically.
- ``disk.atomic.atomic_save_npy``: Save a numeric array as ``.npy`` (no pickle) atomically.
- ``edit.swap``: Put one value into a project field and return the old value and its position
  (``Edit`` applies and reverts lists of them).
- ``changes.remember``: Record that ``file`` holds ``data`` as far as ``project`` knows (after a
  load or save).
- ``changes.carry_known``: Let ``target`` know what ``source`` knows of its file (nothing if it
  knows nothing).
- ``changes.was_loaded``: Whether ``project`` came from (or was since saved to) a folder on disk by
  this process.
- ``changes.check_unchanged``: Raise ``ProjectChangedError`` if another program rewrote ``file``
  since ``project`` read it.
- ``check.is_template_path``: Whether a view's template names a JSON file rather than a built-in
  template.
- ``check.name_problem``: Why a joint or template name is unusable in an output file, or None.
- ``check.template_problem``: Why parsed template JSON is refused before fitting (too big, not an
  object), or None.
- ``check.parse_axis``: A view axis from a name, a 3-sequence or an ``"x,y,z"`` string; raises
  ``ValueError``.
- ``holds.frame_holds``: The hold of each frame of a cycle, in frame steps (1 where none is set).
- ``holds.hold_problem``: Why a value cannot be a frame hold, or None.
- ``holds.decode_holds``: The ``holds`` object of project.json, checked against the snapshots.
- ``holds.encode_holds``: The ``holds`` object to save: the holds that differ from 1.
- ``disk.imageio.reduction_factor``: The smallest integer ``f`` with ``ceil(width/f) *
  ceil(height/f) <= max_pixels``.
- ``disk.imageio.image_info``: What ``load_image(path, max_pixels=...)`` returns, from the file
  header alone.
- ``disk.imageio.load_image_with_info``: ``load_image`` and the ``ImageInfo`` that maps its pixels
  back to the file's.
- ``disk.imageio.load_image``: A photo as uint8 (H, W, 3) RGB or (H, W, 4) RGBA, upright, at most
  ``max_pixels``.
- ``disk.imageio.load_mask``: A mask file as bool (H, W): alpha > 127 when the file has alpha, else
  gray > 127.
- ``disk.imageio.save_mask``: Write a bool (H, W) mask as an 8-bit single-channel 0/255 PNG,
  atomically.
- ``disk.io.load_project``: Read and validate a project folder; raises a ``ProjectError`` naming
  file and field.
- ``disk.folder_files.message_without_path``: An error's message without the leading ``PATH: ``.
- ``disk.folder_files.check_matrix``: A (size, size) real matrix without NaN, as float64.
- ``disk.folder_files.parse_json``: Strict JSON: UTF-8, an object at the top, no duplicate keys, no
  NaN/Infinity.
- ``disk.folder_files.resolve_inside``: The file a project-relative path names, refusing anything
  that leaves ``folder``.
- ``disk.folder_files.matrix_problem``: Why a square distance matrix is unusable (negative or
  asymmetric entries), or None.
- ``disk.io.save_project``: Write ``project`` into ``folder`` (default: ``project.folder``)
  atomically.
- ``disk.save_plan.remove_unreferenced``: After a save: drop masks and matrices project.json no
  longer names, and killed saves' temps.
- ``disk.io.new_project``: A project with one view per photo, not yet saved (views hold absolute
  paths).
- ``coco.quiet_pycocotools``: pycocotools' decoder warns about NumPy 2's ``copy`` keyword; the masks
  are right.
- ``coco.read_coco``: A COCO instances document (bounded read), with ``images`` and ``annotations``
  lists.
- ``coco.find_image``: The image entry with ``image_id``, else the one whose file name is the
  photo's.
- ``coco.check_image_size``: The image entry's width and height must be whole numbers equal to the
  photo's.
- ``coco.categories``: Category id -> name (entries without a whole-number id are left out).
- ``coco.category_ids``: The ids ``--category NAME|ID`` selects (None: all).
- ``coco.instance_masks``: Every (matching) instance of ``image`` as (cropped mask, box, name).
- ``coco.annotation_mask``: A photo-sized bool mask of one COCO segmentation, checked first.
- ``coco.check_polygons``: Polygons as lists of floats: each 3+ points, finite, near the photo.
- ``coco.check_rle``: The run lengths of an RLE, checked against the photo's size.
- ``coco.compressed_counts``: The run lengths of COCO's compressed RLE string.
- ``outputs.protected``: What a command's outputs must never replace: the project's folder and
  photos, the inputs.
- ``outputs.check_output``: Refuse an output path over the project, its photos or the command's
  inputs, or one that cannot be written.
- ``outputs.check_save_folder``: Refuse a Save as folder that holds files or lies inside the
  project's folder.
- ``outputs.check_template_output``: Refuse a template file over ``project.json``, a photo, or in
  ``masks/`` or ``results/``.
- ``disk.lock.lock_holder``: Who holds (or last held) the lock of ``folder``, as text for a message.
- ``disk.lock.folder_lock``: Hold the advisory lock of an existing ``folder``; wait up to ``wait`` s
  for it.
- ``migrate.document_version``: The schema version of a parsed project.json; raises for a missing or
  bad one.
- ``migrate.migrate_document``: Bring a parsed project.json to ``SCHEMA_VERSION`` (a new dict;
  the input is kept).
- ``model.as_rng``: A ``numpy.random.Generator`` from a seed, a generator, or None (fresh entropy).
- ``model.mask_digest``: A short content hash of a mask, for result fingerprints.
- ``model.fingerprint``: A stable hash of JSON-able parts (strings, numbers, lists, dicts).
- ``results.saved``: A result field, with how project.json holds it (a codec kind of
  ``result_codec.CODECS`` and its options).
- ``results.frozen_array``: A read-only array: ``array`` itself when already read only, else a
  copy.
- ``result_codec.snapshot_ids``: A list of snapshot ids, all of ``view`` (and distinct when
  ``unique``).
- ``result_codec.result_ids``: The snapshot ids a result's ``ids`` fields hold.
- ``result_codec.decode_result``: One result of type ``cls`` from its document entry, checked field
  by field.
- ``result_codec.encode_result``: The document entry of one result: every field but its key.
- ``disk.safefile.check_regular_file``: The ``stat`` of ``path`` if it is a regular file no larger
  than ``limit``.
- ``disk.safefile.read_limited``: The bytes of a regular file of at most ``limit`` bytes (checked
  before reading).
- ``disk.safefile.json_depth``: The deepest nesting of arrays/objects in JSON bytes (strings
  skipped).
- ``disk.safefile.load_json_file``: Parse a JSON file with its size and nesting bounded.
- ``disk.safefile.parse_json_bytes``: Strict JSON (UTF-8, no NaN, nesting bounded) from bytes.
- ``disk.safefile.json_failure``: A JSON parse failure in words (Python's integer-digits limit said
  plainly).
- ``disk.safefile.load_npy``: One numeric array from an ``.npy`` file (no pickle), its header
  checked first.
- ``schema.decode_project``: A ``Project`` from a version-2 document; raises a ``ProjectError`` on
  any problem.
- ``schema.encode_project``: The version-2 document of a project; the callbacks name (and plan) each
  file.
"""

from herdstudio.core.catalog import exports

__getattr__, __dir__, __all__ = exports(__name__, __doc__)
