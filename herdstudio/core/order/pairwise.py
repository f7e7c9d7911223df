"""The pairs of a distance matrix in blocks on a thread pool, and OpenCV's extractor on them.

``blocks`` cuts the upper triangle of an N x N matrix into block pairs; ``run_blocks``
runs a function on each on a thread pool with bounded memory, progress and Stop. Both
``shape_context.counts_matrix`` (herdstudio's batched Eq. 1) and ``opencv_matrix``
(OpenCV's ShapeContextDistanceExtractor, pair by pair) use them.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from typing import Any

import cv2
import numpy as np

from herdstudio.core.errors import OrderingError
from herdstudio.core.project.model import Progress

Block = tuple[int, int, int, int]
"""Rows ``i0:i1`` and columns ``j0:j1`` of the matrix."""


def blocks(count: int, size: int) -> list[Block]:
    """Upper-triangle block pairs ``(i0, i1, j0, j1)`` covering every pair i <= j once.

    A block on the diagonal is cut in three (two half-size diagonal blocks and the square
    between them), so a quarter of the pairs below its diagonal are not computed.

    Parameters
    ----------
    count : int
        Rows (and columns) of the matrix.
    size : int
        Rows of one block side.

    Returns
    -------
    list of (int, int, int, int)
        Row range, then column range, with ``i0 <= j0``.
    """
    starts = list(range(0, count, size))
    out = []
    for a, i in enumerate(starts):
        i1 = min(i + size, count)
        half = i + (i1 - i + 1) // 2
        if i1 - i > 1:
            out += [(i, half, i, half), (i, half, half, i1), (half, i1, half, i1)]
        else:
            out.append((i, i1, i, i1))
        out += [(i, i1, j, min(j + size, count)) for j in starts[a + 1 :]]
    return out


def _pairs_in(block: Block) -> int:
    """Distinct pairs i < j in a block."""
    i0, i1, j0, j1 = block
    if i0 == j0:
        m = i1 - i0
        return m * (m - 1) // 2
    return (i1 - i0) * (j1 - j0)


def run_blocks(
    tasks: Sequence[Block],
    work: Callable[[Block], Any],
    store: Callable[[Block, Any], None],
    *,
    workers: int,
    progress: Progress | None,
    total: int,
) -> None:
    """Run ``work(block)`` on a thread pool, ``store(block, result)`` and report progress.

    At most ``2 * workers`` blocks are in flight (bounded memory); a ``Cancelled`` raised
    by ``progress`` cancels the rest.

    Parameters
    ----------
    tasks : sequence of (int, int, int, int)
        The blocks (``blocks``), run in this order.
    work : callable ``(block) -> result``
        Runs on a worker thread.
    store : callable ``(block, result) -> None``
        Runs on the calling thread, as each block finishes.
    workers : int
        Threads.
    progress : callable ``(done, total) -> None``, optional
        Pairs done so far; may raise ``Cancelled``.
    total : int
        Pairs in all.

    Raises
    ------
    Cancelled
        From ``progress``; blocks not started are dropped.
    """
    done = 0
    pending: dict[Future, Block] = {}
    queue = list(tasks)[::-1]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        try:
            while queue or pending:
                while queue and len(pending) < 2 * workers:
                    block = queue.pop()
                    pending[pool.submit(work, block)] = block
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    block = pending.pop(future)
                    store(block, future.result())
                    done += _pairs_in(block)
                if progress is not None:
                    progress(done, total)
        finally:
            for future in pending:
                future.cancel()


def opencv_matrix(
    points: np.ndarray,
    *,
    rotation_invariant: bool,
    workers: int,
    names: Sequence[str],
    progress: Progress | None,
) -> np.ndarray:
    """OpenCV's ShapeContextDistanceExtractor on every pair, symmetrized (mean both ways).

    Parameters
    ----------
    points : (N, n, 2) float ndarray
        Each snapshot's sampled contour points.
    rotation_invariant : bool
        The extractor's rotation invariance.
    workers : int
        Threads (each with its own extractor).
    names : sequence of str
        Labels of the snapshots in messages.
    progress : callable ``(done, total) -> None``, optional
        May raise ``Cancelled``.

    Returns
    -------
    (N, N) float64 ndarray
        Symmetric, zero diagonal.

    Raises
    ------
    OrderingError
        Where OpenCV fails or gives no finite distance.
    """
    count = len(points)
    local = threading.local()
    shapes = [np.ascontiguousarray(p, dtype=np.float32).reshape(1, -1, 2) for p in points]

    def extractor() -> cv2.ShapeContextDistanceExtractor:
        if not hasattr(local, "extractor"):
            local.extractor = cv2.createShapeContextDistanceExtractor()
            local.extractor.setRotationInvariant(rotation_invariant)
        return local.extractor

    def work(block: Block) -> list[tuple[int, int, float]]:
        i0, i1, j0, j1 = block
        out = []
        for i in range(i0, i1):
            for j in range(max(j0, i + 1), j1):
                try:
                    ab = extractor().computeDistance(shapes[i], shapes[j])
                    ba = extractor().computeDistance(shapes[j], shapes[i])
                except cv2.error as error:
                    message = str(error).strip().splitlines()[-1]
                    raise OrderingError(
                        f"OpenCV's shape context failed on {names[i]} and {names[j]}: {message}"
                    ) from None
                if not (np.isfinite(ab) and np.isfinite(ba)):
                    raise OrderingError(
                        f"OpenCV's shape context gave no finite distance for {names[i]} "
                        f"and {names[j]}; try method='herdstudio'"
                    )
                out.append((i, j, 0.5 * (ab + ba)))
        return out

    matrix = np.zeros((count, count))

    def store(block: Block, values: list[tuple[int, int, float]]) -> None:
        for i, j, value in values:
            matrix[i, j] = matrix[j, i] = value

    total = count * (count - 1) // 2
    run_blocks(blocks(count, 8), work, store, workers=workers, progress=progress, total=total)
    return matrix
