"""The sparse LU factorization of the integrator's Newton matrices against dense linear algebra."""

import numpy as np
import pytest

from hybrid_hev.integrate.linalg import lu_factor, lu_solve


def sparse_matrix(rng, n, density):
    """A well-conditioned matrix with about ``density`` of its off-diagonal entries nonzero, whose
    small diagonal forces row swaps."""
    a = np.where(rng.random((n, n)) < density, rng.normal(size=(n, n)), 0.0)
    a[np.diag_indices(n)] = 0.1 * rng.normal(size=n)
    return a + 3.0 * np.eye(n)[rng.permutation(n)]


@pytest.mark.parametrize("density", [0.1, 0.4, 1.0])
def test_the_solves_agree_with_a_dense_solve(density):
    rng = np.random.default_rng(7)
    for _ in range(20):
        n = int(rng.integers(1, 18))
        a = sparse_matrix(rng, n, density)
        lu, pattern = a.copy(), np.empty((2, n, n + 1), dtype=np.int64)
        assert lu_factor(lu, pattern)
        for _ in range(3):
            b = rng.normal(size=n)
            x = b.copy()
            lu_solve(lu, pattern, x)
            np.testing.assert_allclose(a @ x, b, rtol=0.0, atol=1e-12 * np.abs(b).max() * np.linalg.cond(a))


def test_the_factors_hold_the_reciprocal_diagonal_and_reproduce_the_permuted_matrix():
    rng = np.random.default_rng(3)
    n = 9
    a = sparse_matrix(rng, n, 0.3)
    lu, pattern = a.copy(), np.empty((2, n, n + 1), dtype=np.int64)
    assert lu_factor(lu, pattern)
    lower = np.tril(lu, -1) + np.eye(n)
    upper = np.triu(lu, 1) + np.diag(1.0 / np.diag(lu))
    permuted = a.copy()
    for k in range(n):  # the row swaps in the order made
        p = pattern[0, k, n]
        permuted[[k, p]] = permuted[[p, k]]
    np.testing.assert_allclose(lower @ upper, permuted, atol=1e-12)
    for i in range(n):  # the recorded pattern is exactly the factors' nonzeros
        assert list(pattern[0, i, 1:pattern[0, i, 0] + 1]) == list(np.flatnonzero(lu[i, :i]))
        assert list(pattern[1, i, 1:pattern[1, i, 0] + 1]) == list(i + 1 + np.flatnonzero(lu[i, i + 1:]))


def test_a_singular_matrix_is_reported():
    a = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0]])
    assert not lu_factor(a.copy(), np.empty((2, 3, 4), dtype=np.int64))
