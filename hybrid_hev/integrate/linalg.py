"""LU factorization with partial pivoting for the small Newton matrices, compiled.

The matrices are sparse (most entries of the powertrain's Jacobian are exact zeros, and so are most
entries of its factors), so the factorization skips zero multipliers and zero entries of the pivot
row, and records the nonzero pattern of the factors for the solves. Every sum runs over the same
terms in the same order as the dense algorithm, less terms that are exact zeros.

U's diagonal is stored as its reciprocals: the back substitution is a chain of dependent operations,
and a multiplication is a few cycles of it where a division is a dozen or more.
"""

import numba as nb


@nb.njit(cache=True, error_model="numpy")
def lu_factor(a, pattern):
    """Factor the square matrix ``a`` in place (L unit lower, U upper with the reciprocals of its
    diagonal on the diagonal). ``pattern`` (integers, shape
    (2, n, n + 1)) receives the nonzeros of L (``pattern[0]``) and of U above its diagonal
    (``pattern[1]``): row i holds their count, then their columns in increasing order. L's row k has
    at most k nonzeros, so the last place of ``pattern[0, k]`` holds the row swapped with row k at
    step k. Returns False if the matrix is singular."""
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        pattern[0, k, n] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        m = 0  # row k is final now: U's row k
        for j in range(k + 1, n):
            if a[k, j] != 0.0:
                m += 1
                pattern[1, k, m] = j
        pattern[1, k, 0] = m
        inv = 1.0 / a[k, k]
        a[k, k] = inv
        for i in range(k + 1, n):
            a[i, k] *= inv
            f = a[i, k]
            if f != 0.0:
                for c in range(1, m + 1):
                    j = pattern[1, k, c]
                    a[i, j] -= f * a[k, j]
    for i in range(n):  # L's rows, after the last row swap
        m = 0
        for j in range(i):
            if a[i, j] != 0.0:
                m += 1
                pattern[0, i, m] = j
        pattern[0, i, 0] = m
    return True


@nb.njit(cache=True, error_model="numpy")
def lu_solve(lu, pattern, b):
    """Solve in place for the factorization and pattern of :func:`lu_factor`; ``b`` (length n) is
    overwritten."""
    n = lu.shape[0]
    for k in range(n):
        p = pattern[0, k, n]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for c in range(1, pattern[0, i, 0] + 1):
            j = pattern[0, i, c]
            s -= lu[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for c in range(1, pattern[1, i, 0] + 1):
            j = pattern[1, i, c]
            s -= lu[i, j] * b[j]
        b[i] = s * lu[i, i]
