import numpy as np
import pytest

from herdstudio.core.errors import OrderingError
from herdstudio.core.order.layout import classical_mds


def _pairwise(points: np.ndarray) -> np.ndarray:
    return np.linalg.norm(points[:, None] - points[None], axis=-1)


def test_planar_points_are_recovered_up_to_a_rigid_motion(rng):
    points = rng.normal(size=(12, 2)) * [5.0, 1.0]
    coords = classical_mds(_pairwise(points))
    np.testing.assert_allclose(_pairwise(coords), _pairwise(points), atol=1e-9)
    assert np.allclose(coords.mean(axis=0), 0.0)
    assert coords[:, 0].std() >= coords[:, 1].std()


def test_layout_is_deterministic_and_sign_stable(rng):
    d = _pairwise(rng.normal(size=(8, 3)))
    a, b = classical_mds(d), classical_mds(d.copy())
    np.testing.assert_array_equal(a, b)
    for axis in range(2):
        assert a[np.argmax(np.abs(a[:, axis])), axis] > 0


@pytest.mark.parametrize("n", [0, 1, 2])
def test_tiny_and_degenerate_inputs(n):
    d = np.ones((n, n)) - np.eye(n)
    coords = classical_mds(d)
    assert coords.shape == (n, 2)
    if n == 2:
        assert np.isclose(np.linalg.norm(coords[0] - coords[1]), 1.0)
        assert np.allclose(coords[:, 1], 0.0)
    assert np.all(classical_mds(np.zeros((4, 4))) == 0)


@pytest.mark.parametrize(
    "bad", [np.zeros((2, 3)), np.array([[0, 1], [2, 0.0]]), np.array([[0, np.nan], [np.nan, 0]])]
)
def test_bad_matrices_are_refused(bad):
    with pytest.raises(OrderingError):
        classical_mds(bad)
