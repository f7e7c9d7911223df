"""The per-point costs of Eq. 1 and Eq. 1 between two histogram sets (report §2.1.1).

``c`` is the Euclidean distance between histograms, the chi-square statistic
``0.5 * sum (f - h)^2 / (f + h)``, or the Hellinger distance (Euclidean between
square-root histograms). These are the reference versions, one pair at a time;
``shape_context.counts_matrix`` computes the same numbers for many pairs at once.
"""

from __future__ import annotations

import numpy as np

COSTS = ("euclidean", "chi-square", "hellinger")


def cost_matrix(f: np.ndarray, h: np.ndarray, *, cost: str = "euclidean") -> np.ndarray:
    """The (len(f), len(h)) matrix of per-point costs between two histogram sets.

    Parameters
    ----------
    f, h : (m, d) and (k, d) float ndarray
        Histograms, one per row.
    cost : {"euclidean", "chi-square", "hellinger"}
        The point cost.

    Returns
    -------
    (m, k) float64 ndarray
        ``c(f_i, h_j)``.
    """
    f, h = np.asarray(f, np.float64), np.asarray(h, np.float64)
    if cost == "euclidean":
        sq = (f * f).sum(1)[:, None] + (h * h).sum(1)[None, :] - 2.0 * f @ h.T
        return np.sqrt(np.maximum(sq, 0.0))
    if cost == "chi-square":
        return chi_square_costs(f, h)
    if cost == "hellinger":
        return cost_matrix(np.sqrt(f), np.sqrt(h), cost="euclidean")
    raise ValueError(f"unknown shape cost {cost!r}; use one of {COSTS}")


def shape_distance(f: np.ndarray, h: np.ndarray, *, cost: str = "euclidean") -> float:
    """Eq. 1 between two histogram sets: nearest neighbours both ways, averaged, added.

    Parameters
    ----------
    f, h : (m, d) and (k, d) float ndarray
        Histograms, one per row.
    cost : {"euclidean", "chi-square", "hellinger"}
        The point cost.

    Returns
    -------
    float
        ``mean_i min_j c + mean_j min_i c``.
    """
    c = cost_matrix(f, h, cost=cost)
    return float(c.min(axis=1).mean() + c.min(axis=0).mean())


def chi_square_costs(f: np.ndarray, h: np.ndarray) -> np.ndarray:
    """``0.5 * sum_k (f_k - h_k)^2 / (f_k + h_k)`` for every row pair, one bin at a time.

    Uses ``(f - h)^2 / (f + h) = f + h - 4 f h / (f + h)``; a bin empty on either side
    contributes ``f + h`` (its harmonic part is 0), so only shared bins are divided.

    Parameters
    ----------
    f, h : (m, d) and (k, d) float64 ndarray
        Histograms (or counts), one per row.

    Returns
    -------
    (m, k) float64 ndarray
        The chi-square statistic of every row pair, never negative.
    """
    out = 0.5 * (f.sum(1)[:, None] + h.sum(1)[None, :])
    product = np.empty_like(out)
    total = np.empty_like(out)
    for k in range(f.shape[1]):
        a, b = f[:, k], h[:, k]
        if not (a.any() and b.any()):
            continue
        np.multiply.outer(a, b, out=product)
        np.add.outer(a, b, out=total)
        total += 1e-300  # 0 / 0 -> 0
        product /= total
        product *= 2.0
        out -= product
    return np.maximum(out, 0.0)
