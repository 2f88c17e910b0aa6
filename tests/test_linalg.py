"""The sparse LU factorization of the integrator's Newton matrices against dense linear algebra."""

import numpy as np
import pytest

from hybrid_hev.integrate.linalg import lu_factor, lu_refactor, lu_solve, lu_solve_pair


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
        lu, pattern = a.copy(), np.empty((4, n, n + 1), dtype=np.int64)
        assert lu_factor(lu, pattern)
        for _ in range(3):
            b = rng.normal(size=n)
            x = b.copy()
            lu_solve(lu, pattern, x)
            np.testing.assert_allclose(a @ x, b, rtol=0.0, atol=1e-12 * np.abs(b).max() * np.linalg.cond(a))


@pytest.mark.parametrize("density", [0.1, 0.4, 1.0])
def test_a_pair_of_solves_gives_each_solve_bit_for_bit(density):
    rng = np.random.default_rng(11)
    for _ in range(20):
        n = int(rng.integers(1, 18))
        lu, pattern = sparse_matrix(rng, n, density), np.empty((4, n, n + 1), dtype=np.int64)
        assert lu_factor(lu, pattern)
        b, c = rng.normal(size=n), rng.normal(size=n) * 10.0 ** rng.integers(-8, 8, size=n)
        x, y = b.copy(), c.copy()
        lu_solve(lu, pattern, x)
        lu_solve(lu, pattern, y)
        lu_solve_pair(lu, pattern, b, c)
        assert b.tobytes() == x.tobytes() and c.tobytes() == y.tobytes()


def test_the_factors_hold_the_reciprocal_diagonal_and_reproduce_the_permuted_matrix():
    rng = np.random.default_rng(3)
    n = 9
    a = sparse_matrix(rng, n, 0.3)
    lu, pattern = a.copy(), np.empty((4, n, n + 1), dtype=np.int64)
    assert lu_factor(lu, pattern)
    lower = np.tril(lu, -1) + np.eye(n)
    upper = np.triu(lu, 1) + np.diag(1.0 / np.diag(lu))
    permuted = a.copy()
    for k in range(n):  # the row swaps in the order made
        p = pattern[0, k, n]
        permuted[[k, p]] = permuted[[p, k]]
    np.testing.assert_allclose(lower @ upper, permuted, atol=1e-12)
    for i in range(n):  # nothing cancels in a random matrix: the recorded pattern is the factors' nonzeros
        assert list(pattern[0, i, 1:pattern[0, i, 0] + 1]) == list(np.flatnonzero(lu[i, :i]))
        assert list(pattern[1, i, 1:pattern[1, i, 0] + 1]) == list(i + 1 + np.flatnonzero(lu[i, i + 1:]))


def test_an_entry_that_cancels_to_zero_stays_in_the_pattern():
    a = np.array([[4.0, 2.0, 1.0], [2.0, 1.0, 5.0], [0.0, 3.0, 1.0]])  # row 1 - row 0 / 2 cancels at (1, 1)
    lu, pattern = a.copy(), np.empty((4, 3, 4), dtype=np.int64)
    assert lu_factor(lu, pattern)
    assert pattern[0, 1, 3] == 2  # the cancelled row swaps down at step 1 ...
    assert lu[2, 1] == 0.0 and list(pattern[0, 2, :3]) == [2, 0, 1]  # ... and keeps its entry in column 1
    x = np.array([1.0, 2.0, 3.0])
    lu_solve(lu, pattern, x)
    np.testing.assert_allclose(a @ x, [1.0, 2.0, 3.0], rtol=1e-14)


def test_a_singular_matrix_is_reported():
    a = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0]])
    assert not lu_factor(a.copy(), np.empty((4, 3, 4), dtype=np.int64))


def newton_matrix(jac, h):
    return np.eye(jac.shape[0]) - h * jac


def permuted_product(lu, pattern):
    """P A from the factors: L U."""
    n = lu.shape[0]
    return (np.tril(lu, -1) + np.eye(n)) @ (np.triu(lu, 1) + np.diag(1.0 / np.diag(lu)))


def permuted(a, pattern):
    out = a.copy()
    for k in range(a.shape[0]):
        p = pattern[0, k, a.shape[0]]
        out[[k, p]] = out[[p, k]]
    return out


@pytest.mark.parametrize("density", [0.1, 0.3, 0.6])
def test_a_refactorization_along_the_recorded_pattern_factors_the_new_matrix(density):
    rng = np.random.default_rng(11)
    same_pivots = kept = refused = 0
    for _ in range(30):
        n = int(rng.integers(2, 18))
        jac = np.where(rng.random((n, n)) < density, rng.normal(scale=10.0, size=(n, n)), 0.0)
        recorded = np.empty((4, n, n + 1), dtype=np.int64)
        assert lu_factor(newton_matrix(jac, 0.01), recorded)
        for h in (0.005, 0.011, 0.02, 0.06, 0.3):
            fresh, fresh_pattern = newton_matrix(jac, h), np.empty((4, n, n + 1), dtype=np.int64)
            assert lu_factor(fresh, fresh_pattern)
            again, pattern = newton_matrix(jac, h), recorded.copy()
            if not lu_refactor(again, pattern):
                refused += 1  # only where partial pivoting swaps other rows
                assert any(fresh_pattern[0, k, n] != recorded[0, k, n] for k in range(n))
                continue
            assert np.array_equal(pattern, recorded)
            np.testing.assert_allclose(permuted_product(again, pattern), permuted(newton_matrix(jac, h), pattern),
                                       atol=1e-12 * np.abs(newton_matrix(jac, h)).max() * n)
            if all(fresh_pattern[0, k, n] == recorded[0, k, n] for k in range(n)):
                same_pivots += 1  # the same swaps: the fresh factors, bit for bit, and their pattern
                assert np.array_equal(again, fresh)
                for plane in (0, 1, 2):
                    for i in range(n):
                        count = fresh_pattern[plane, i, 0]
                        assert list(pattern[plane, i, :count + 1]) == list(fresh_pattern[plane, i, :count + 1])
                assert np.array_equal(pattern[3, :, :n], fresh_pattern[3, :, :n])
            else:
                kept += 1  # recorded pivots that are no longer the largest, but not below a tenth of it
    assert same_pivots > kept > 0 and refused > 0


def test_a_recorded_pivot_is_kept_down_to_a_tenth_of_the_largest_entry_of_its_column():
    jac = np.array([[0.0, 0.0], [-50.0, 0.0]])  # W = [[1, 0], [50 h, 1]]: row 1 leads column 0 above h = 0.02
    pattern = np.empty((4, 2, 3), dtype=np.int64)
    assert lu_factor(newton_matrix(jac, 0.01), pattern) and pattern[0, 0, 2] == 0
    assert lu_refactor(newton_matrix(jac, 0.15), pattern)  # 1 against 7.5: kept
    assert not lu_refactor(newton_matrix(jac, 0.25), pattern)  # 1 against 12.5: below a tenth
    assert lu_factor(newton_matrix(jac, 0.25), pattern) and pattern[0, 0, 2] == 1


def test_a_matrix_singular_at_the_refactored_step_is_refused():
    jac = np.array([[1.0, 0.0], [0.0, 0.0]])  # W = [[1 - h, 0], [0, 1]] is singular at h = 1
    pattern = np.empty((4, 2, 3), dtype=np.int64)
    assert lu_factor(newton_matrix(jac, 0.5), pattern)
    assert not lu_refactor(newton_matrix(jac, 1.0), pattern)
