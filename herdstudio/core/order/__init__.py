"""Ordering cut-outs into a motion cycle: shape distances, snapshot graph, motion-path search.

Public functions, by module:

- ``layout.classical_mds``: Coordinates whose Euclidean distances best match ``distances``
  (Torgerson MDS).
- ``left_out.partial_reasons``: For each mask, why it looks like only part of an animal ("" when
  whole).
- ``left_out.touches_edge``: Whether the snapshot's mask reaches the border of its photo.
- ``left_out.photo_size``: The (width, height) of a view's photo read from its header.
- ``left_out.view_partials``: The view's partial snapshots (not excluded by hand) and why.
- ``left_out.not_in_cycle_reasons``: A readable reason for every snapshot of the view not in its
  cycle.
- ``quality.cycle_quality``: The verdict of a cycle played in ``order`` ("smooth", "jerky", ...) and
  its numbers.
- ``quality.stored_quality``: The verdict of a stored cycle over its view's stored distances.
- ``quality.quality_notes``: A note with the verdict of each view's stored cycle.
- ``view_pose.silhouette_traits``: The aspect, mirror symmetry, leg gap and leg ratio of one mask.
- ``view_pose.herd_view_poses``: Each mask's view and pose against the herd's medians.
- ``view_pose.herd_reasons``: For each mask, why its view or pose does not belong to a side-on
  cycle.
- ``view_pose.reason_rank``: Where a ``herd_reasons`` reason stands in ``KINDS`` (surest first).
- ``view_pose.calf_reasons``: For each mask, a flag when it is much smaller than the herd with other
  proportions.
- ``view_pose.view_poses``: Each snapshot's view and pose against the rest of the view's herd.
- ``view_pose.view_reasons``: The view's snapshots whose view or pose does not belong, and why.
- ``view_pose.view_calves``: Of the snapshots ``ids``, the ones flagged as a calf, and why.
- ``view_pose.breaking_calves``: The flagged calves whose nearest shape distance is far beyond the
  herd's.
- ``layout.separate_nodes``: ``coords`` scaled to fit [-1, 1] and nudged apart until no two are
  closer than ``min_gap``.
- ``path.nodes.check_distances``: The matrix as float64 if it is square, finite, non-negative and
  symmetric.
- ``path.nodes.find_outliers``: Nodes whose smallest distance to the other ``nodes`` exceeds mu + c
  * sigma of those.
- ``path.nodes.find_extremes``: The two of ``nodes`` farthest apart (ties: the first pair in input
  order).
- ``path.motion.order_cycle``: Order the snapshots of a distance matrix into a motion cycle (see
  module docstring).
- ``ordering.distances_inputs``: Fingerprint of what the view's distance matrix is computed from.
- ``ordering.compute_distances``: The shape-distance matrix of the view's snapshots that are not
  excluded.
- ``ordering.left_out_reasons``: Why each snapshot of the view is not in its cycle, by id.
- ``ordering.left_out_and_flagged``: ``left_out_reasons`` and ``flagged_reasons`` of one view, each
  rule run once.
- ``ordering.ordered_left_out``: The snapshots the ordering leaves out before it starts (partial,
  view or pose), and why.
- ``ordering.flagged_reasons``: Snapshots the ordering keeps although a rule flags them, and why.
- ``ordering.flagged_calves``: The ordered snapshots flagged as a calf, and why.
- ``ordering.cycle_inputs``: Fingerprint of what the view's motion cycle is computed from.
- ``ordering.compute_cycle``: The view's motion cycle, from ``distances`` when given (else computed
  now).
- ``path.cost.step_deltas``: How the sums of steps and of squared steps change when steps give way
  to others.
- ``path.cost.swap_deltas``: How those sums change when two nodes that are not neighbours trade
  places.
- ``path.cost.removal_deltas``: How the sums of steps and of squared steps change when each node is
  cut out from between its neighbours.
- ``path.cost.min_length``: Fewest nodes of a path of this kind: 2 for a half cycle, 3 for a full
  one.
- ``path.cost.aggregate_cost``: Eq. 5 from the path's sums (broadcasts over arrays).
- ``path.cost.path_steps``: The step distances of a path, with the closing step last for a full
  cycle.
- ``path.cost.path_cost``: Eq. 2-5 for one path over a normalized distance matrix (the reference
  version).
- ``path.cost.played_cost``: Eq. 5 of the loop as played: a full cycle as is, a half cycle back and
  forth.
- ``path.cost.batch_costs``: Eq. 5 for many paths at once: ``paths`` (B, W) int, row b valid up to
  ``lengths[b]``.
- ``path.kicks.random_move``: A kick: one random remove, insert, replace, reverse or relocate of
  ``path``, or None where it cannot apply.
- ``pinned.pinned_constraints``: The constraints that pin ``order``: a half cycle's ends become its
  forced extremes.
- ``pinned.score_order``: The view's cycle played in exactly ``order``: its Eq. 2-5 cost, terms and
  extremes.
- ``path.local.descend``: Steepest descent to a local optimum: (path, cost, moves costed).
- ``path.kicks.start_path``: The shortest allowed path: the extremes, the pinned nodes in order, one
  more if needed.
- ``path.kicks.kick``: ``strength`` random moves (remove, insert, replace, reverse, relocate) that
  stay valid.
- ``path.local.patience``: Rounds without a new best after which the default local search stops.
- ``path.local.iterated_local_search``: Descend from the shortest path, then rounds of kick-and-
  descend.
- ``path.graph.carried_sums``: Each node's summed distance to the path ``new``, from ``old``'s.
- ``path.graph.neighbour_lists``: The (N, k) nearest other nodes of every node, nearest first.
- ``path.graph.nonzero``: ``np.flatnonzero`` without its wrappers.
- ``path.search.pinned_ok``: Whether every pinned node is on ``path``, in the pinned relative order.
- ``path.search.pinned_ok_batch``: ``pinned_ok`` for every row of a padded path batch.
- ``path.search.count_paths``: How many distinct paths (full cycles up to rotation and reflection)
  ``size`` nodes have.
- ``path.search.exhaustive``: The exact optimum by enumerating every path (ties: the first
  enumerated).
- ``path.sampling.sample_paths``: ``count`` random paths as in Appendix A, padded to (count, m), and
  their lengths.
- ``path.sampling.random_search``: The best of ``evaluations`` random paths (the report's method).
- ``path.sampling.xu_evaluations``: Paths drawn by Algorithm 1: K per temperature while T > limit,
  plus the first.
- ``path.sampling.annealing_xu``: Xu et al.'s Algorithm 1 with the acceptance test corrected;
  returns the best seen.
- ``path.sparse.rounds``: (most kick rounds, rounds without a new best before stopping) of a chain.
- ``path.sparse.chains``: Independent kick chains of a default run (4 up to 100 nodes, then 2).
- ``path.sparse.changed_nodes``: Mask of the nodes of ``new`` whose neighbours on the path differ.
- ``path.sparse.sparse_descend``: Steepest descent over the candidate-list moves.
- ``path.sparse.global_kick``: ``strength`` random valid moves anywhere on the path.
- ``path.sparse.sparse_local_search``: Descend from the shortest path, then rounds of kick and
  descent on candidate lists (the default above 60 snapshots).
- ``pairwise.blocks``: Upper-triangle block pairs covering every pair of an N x N matrix.
- ``pairwise.run_blocks``: Run a function on every block on a thread pool, with progress and Stop.
- ``pairwise.opencv_matrix``: OpenCV's ShapeContextDistanceExtractor on every pair, symmetrized.
- ``point_costs.chi_square_costs``: The chi-square statistic of every pair of rows of two histogram
  sets.
- ``shape_context.shape_context_counts``: Log-polar shape-context bin counts of one or many point
  sets.
- ``shape_context.shape_contexts``: Normalized shape contexts: ``shape_context_counts / (n - 1)``,
  float64.
- ``point_costs.cost_matrix``: The (len(f), len(h)) matrix of per-point costs between two
  histogram sets.
- ``point_costs.shape_distance``: Eq. 1 between two histogram sets: nearest neighbours both ways,
  averaged, added.
- ``shape_context.counts_matrix``: The symmetric (N, N) Eq. 1 matrix of N snapshots' shape-context
  counts (N, n, d).
- ``shape_context.distance_matrix``: The (N, N) shape-distance matrix of N masks (Eq. 1), symmetric
  with zero diagonal.
- ``left_out.medians_without_each``: ``out[i]`` = the median of ``values`` without ``values[i]`` (n
  >= 2): one sort, not n.
"""

from herdstudio.core.catalog import exports

__getattr__, __dir__, __all__ = exports(__name__, __doc__)
