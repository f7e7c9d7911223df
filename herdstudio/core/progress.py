"""One progress helper: a long step's own ``progress(done, total)`` as a part of a larger job.

Every long loop of the core takes ``progress(done, total)`` (see ``project.model.Progress``);
a job made of several such steps hands each one ``span(progress, start, end, total)``, so the
caller sees one bar from 0 to ``total`` however the steps count their own work.
"""

from __future__ import annotations

from collections.abc import Callable

Progress = Callable[[int, int], None]
"""``progress(done, total)``; it may raise ``errors.Cancelled`` to stop the work."""


def span(progress: Progress | None, start: int, end: int, total: int) -> Progress | None:
    """A callback that maps a step's ``(done, of)`` onto ``[start, end]`` of ``total``.

    Parameters
    ----------
    progress : callable ``(done, total) -> None`` or None
        The job's callback; it may raise ``errors.Cancelled`` to stop the work.
    start, end : int
        Where the step begins and ends on the job's scale, ``0 <= start <= end <= total``.
    total : int
        The job's scale.

    Returns
    -------
    callable ``(done, of) -> None`` or None
        None when ``progress`` is None, so a step can skip its bookkeeping.

    Examples
    --------
    >>> seen = []
    >>> second_half = span(lambda d, t: seen.append((d, t)), 500, 1000, 1000)
    >>> second_half(1, 4); second_half(4, 4); second_half(0, 0)
    >>> seen
    [(625, 1000), (1000, 1000), (1000, 1000)]
    """
    if progress is None:
        return None

    def report(done: int, of: int) -> None:
        fraction = min(max(done / of, 0.0), 1.0) if of > 0 else 1.0
        progress(start + int((end - start) * fraction), total)

    return report
