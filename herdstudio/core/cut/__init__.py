"""Cutting animals out of the photo: GrabCut segmentation, herd priors, strokes, clean-up.

Public functions, by module:

- ``accept.members_of``: The accepted cut-outs of a view (the herd prior of a new cut).
- ``accept.is_unlocked``: True for a cut a joint cut or Accept may take pixels back from.
- ``accept.count_pieces``: 8-connected pieces of at least ``MIN_PIECE_SHARE`` of the mask.
- ``accept.shape_flags``: The flags a mask earns alone: several pieces, the photo's border.
- ``accept.box_fill``: The share of a box that a number of animal pixels fill.
- ``accept.median_fill``: The herd's fill: the median of its cut-outs' fills.
- ``accept.cut_flags``: What to look at in a cut: several pieces, the border, too small.
- ``accept.snapshot_flags``: A snapshot's flags against the view's other cut-outs (the one rule).
- ``accept.FlagMemo``: ``snapshot_flags`` of a whole view, per-mask parts computed once.
- ``accept.describe_flags``: The flags as words for a status line or the CLI.
- ``accept.new_snapshot``: A new snapshot (fresh id, tight box) from a mask.
- ``accept.looks_like_mask``: True for an image that is a mask rather than a photo.
- ``hand_edits.clip_box``: A float box rounded outwards and clipped to the photo.
- ``hand_edits.union_box``: The smallest box holding two boxes.
- ``hand_edits.reframe``: A mask placed on a False canvas covering another box.
- ``hand_edits.apply_edit``: Apply a brush, eraser or polygon edit to a mask and its box.
- ``herd.herd_cut``: ``segmentation.grabcut`` with the view's accepted cut-outs as prior.
- ``joint.joint_cut``: Cut several boxes together: each pixel to one animal or the background.
- ``together.boxes_overlap``: True when two boxes (x, y, w, h) share a pixel.
- ``together.cut_all``: Herd cuts left to right, then ``joint_cut`` shares out what they claim.
- ``together.cut_one``: ``herd_cut``; a rectangle an earlier unlocked cut took is cut anyway.
- ``expansion.alpha_expansion``: Multi-label graph cut (Potts, contrast-sensitive) by max-flow.
- ``engine.load_engine``: The cut engine by name: herd-aware GrabCut or a SAM ONNX model.
- ``sam_model.SamModel``: A Segment Anything encoder and decoder as ONNX files.
- ``sam_model.model_files``: The encoder and decoder files a model path names (checked to exist).
- ``snapping.snap_lasso``: Lasso clicks joined along the photo's edges (IntelligentScissorsMB).
- ``snapping.snap_stroke``: A brush stroke grown to the superpixels it covers.
- ``shape_prior.herd_shape_prior``: The accepted cut-outs' weighted mean silhouette in a box.
- ``shape_prior.prior_labels``: GrabCut start labels from the shape prior and the colour.
- ``proposals.box_iou``: Intersection over union of two (x, y, w, h) boxes.
- ``proposals.propose_boxes``: Boxes of other animals like the accepted ones, best first.
- ``proposal_check.refine_box``: The box of the animal a cheap cut finds around a proposed box.
- ``proposal_check.hog_window``: The HOG window for boxes like a given one (its aspect).
- ``proposal_check.edge_descriptors``: Unit centred HOG vectors of a box, as seen and mirrored.
- ``proposal_check.edge_similarity``: Cosine similarity of a box's HOG with a reference's.
- ``proposal_color.likelihood``: Per-pixel log likelihood ratio of the animals' colours.
- ``proposal_color.match``: The best places of a ringed silhouette template on the evidence.
- ``proposal_color.score_at``: The ringed template's score at one given box.
- ``proposal_edges.orientation_channels``: Integral images of the gradient per orientation.
- ``proposal_edges.edge_matches``: Where a box's gradient pattern recurs, at scales, mirrored.
- ``cleanup.drop_small_pieces``: Keep the largest piece and every piece of at least
  ``keep_fraction`` of its area.
- ``cleanup.fill_small_holes``: Fill holes of at most ``max_hole_fraction`` of the mask's area.
- ``cleanup.clean_mask``: ``drop_small_pieces`` then ``fill_small_holes``, respecting sure strokes.
- ``cleanup.mask_to_bbox``: The tight (x, y, w, h) box of a mask's True pixels (shifted by
  ``offset``), or None.
- ``cleanup.crop_to_mask``: The mask cut to its tight box, and that box in photo coordinates.
- ``contours.largest_piece``: The largest 8-connected piece of ``mask``, the number of pieces, the
  pixels dropped.
- ``contours.outer_boundaries``: The outer boundary of every piece (pieces inside holes too) as (m,
  2) float64 (x, y).
- ``contours.resample_closed``: ``n`` points spaced evenly by arc length along a closed polyline,
  and its length.
- ``contours.sample_contour``: ``n_points`` points evenly spaced along the outer contours of the
  mask's pieces (specks left out).
- ``contours.resample_pieces``: ``n`` points over several closed polylines, shared by length.
- ``edges.refine_region``: The photo box (x0, y0, x1, y1) to rebuild: the working mask's box
  ``fg_box``
- ``edges.full_resolution_mask``: The photo-resolution mask of ``region`` (x0, y0, x1, y1) from the
  working mask ``fg``.
- ``initial.shrink``: An image reduced by area averaging, over every k-th pixel from far larger.
- ``initial.working_image``: The crop (RGB or RGBA) at ``size`` (w, h), smoothed, as 8-bit CIE Lab.
- ``initial.rect_labels``: Sure background outside ``box`` (x0, y0, x1, y1), a probable-background
  band
- ``initial.core_labels``: A copy of ``labels`` with a sure-foreground ellipse at the centre of
  ``box``.
- ``initial.gmm_log_likelihood``: log p(pixel), float32 (N,), for ``pixels`` (N, 3) under an OpenCV
  GrabCut colour
- ``initial.mark_background_like``: A copy of ``labels`` where the most background-like ``free``
  probable-foreground
- ``grabcut_request.check_image``: The photo as GrabCut needs it (8-bit RGB or RGBA), or ImageError.
- ``grabcut_request.check_rect``: The rectangle as ints clipped to the photo, or MaskError.
- ``grabcut_request.grow_over_strokes``: The rectangle grown to hold every foreground stroke.
- ``grabcut_request.crop_box``: The photo box GrabCut works on: the rectangle and a margin.
- ``grabcut_request.seed_opencv``: Seed OpenCV's RNG, which GrabCut's k-means start draws from.
- ``grabcut_steps.iterate``: GrabCut iterations from labels and models, stopping once converged.
- ``grabcut_steps.fit_models``: GrabCut's colour models fitted to a label map.
- ``grabcut_steps.refine_labels``: A refine's label map: new strokes painted, GrabCut again.
- ``grabcut_steps.clean_labels``: The cleaned foreground, written back into the label map.
- ``grabcut_steps.to_photo``: The working mask at the photo's resolution, sure strokes on top.
- ``grabcut_request.new_strokes``: The strokes a stored cut can be refined with, or None.
- ``grabcut_request.start_cut``: Check a cut's arguments, seed, find what a refine adds.
- ``grabcut_steps.finish_cut``: Final labels to a photo-resolution ``CutResult``.
- ``segmentation.grabcut``: Cut the animal in ``rect`` (x, y, w, h) out of ``image`` (uint8 RGB;
  alpha ignored).
- ``strokes.paint_labels``: A copy of a GrabCut label map with each stroke painted in its label
  code, in order.
- ``strokes.stroke_footprint``: Where any of the strokes paints, as a bool mask of ``shape`` (as
  ``paint_labels``).
- ``strokes.paint_strokes``: A copy of a bool mask with brush strokes added and eraser strokes
  removed, in order.
- ``strokes.polygon_mask``: The filled polygon (lasso) through ``points_xy`` as a bool mask of
  ``shape`` (H, W).
- ``engine.stroke_points``: Point prompts (N, 2) photo x, y and labels (1 animal, 0 not) from
  strokes.
- ``expansion.pair_weights``: GrabCut's contrast-sensitive Potts weights between 8-neighbours of
  ``pixels``.
- ``expansion.expand``: One expansion move of ``alpha`` inside ``window``: ``labels`` updated in
  place; returns the number of pixels that changed. Pixels of the window's outer ring that ``alpha``
  may not take keep the cut exact at the window's border.
- ``expansion.energy``: The energy of a labelling (for tests: every move lowers it or keeps it).
- ``grabcut_steps.near_strokes``: Working pixels within ``REFINE_REACH`` of the box's longer side
  from the strokes.
- ``snapping.outline``: The outer outline (N, 2) at photo pixel centres of ``mask``'s largest piece
  (for a ``("polygon", ...)`` hand edit: ``polygon_mask`` of it gives the piece, holes filled).
"""

from herdstudio.core.catalog import exports

__getattr__, __dir__, __all__ = exports(__name__, __doc__)
