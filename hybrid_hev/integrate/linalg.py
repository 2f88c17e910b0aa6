"""LU factorization with partial pivoting for the small Newton matrices, compiled.

The matrices are sparse (most entries of the powertrain's Jacobian are exact zeros, and so are most
entries of its factors), so the factorization works only on the entries that can be nonzero (those of
the matrix and their fill-in) and records that pattern for the solves. Every sum runs over the same
terms in the same order as the dense algorithm, less terms that are zero.

The integrator factors W = I - h d J for one Jacobian J at many step sizes h. W's nonzeros do not
depend on h, so neither do the factors' for the same row swaps. :func:`lu_refactor` factors W along
the pattern :func:`lu_factor` recorded, with the same row swaps, and with none of the tests of the
pattern: it keeps each recorded pivot while it is at least a tenth of the largest entry its column
offers (threshold partial pivoting, as sparse LU codes use to keep their patterns), and stops where
one falls below, for a fresh factorization. Where the recorded pivots are the largest its factors are
those :func:`lu_factor` gives, bit for bit. Partial pivoting at every step size would choose other
rows in a third of the integrator's factorizations, each then a fresh one.

U's diagonal is stored as its reciprocals: the back substitution is a chain of dependent operations,
and a multiplication is a few cycles of it where a division is a dozen or more. For the same reason
:func:`lu_solve_pair` solves for two right-hand sides at once: their two chains run side by side in
about the time of one.
"""

import numba as nb

# a refactorization keeps the recorded pivot of a column while it is at least this share of the
# column's largest candidate (threshold partial pivoting: element growth at most 1 + 1/0.1 per step)
_PIVOT_THRESHOLD = 0.1


@nb.njit(cache=True, error_model="numpy", inline="always")
def _swap_rows(m, i, k):
    for j in range(m.shape[1]):
        tmp = m[i, j]
        m[i, j] = m[k, j]
        m[k, j] = tmp


@nb.njit(cache=True, error_model="numpy")
def lu_factor(a, pattern):
    """Factor the square matrix ``a`` in place (L unit lower, U upper with the reciprocals of its
    diagonal on the diagonal) and record the factors' pattern in ``pattern`` (integers, shape
    (4, n, n + 1)). The pattern holds the entries that can be nonzero for the nonzeros of ``a`` and
    its row swaps (an entry that cancels to zero stays in it): ``pattern[0]`` L's below the diagonal,
    ``pattern[1]`` U's above it, each row i its count, then the columns in increasing order; L's row
    k has at most k of them, so ``pattern[0, k, n]`` holds the row swapped with row k at step k.
    ``pattern[2, k]`` holds the count, then the rows below the diagonal that can hold a nonzero in
    column k at step k, after its swap, in increasing order. ``pattern[3]`` is the structure itself
    (1 where an entry can be nonzero). Returns False if the matrix is singular."""
    n = a.shape[0]
    structure = pattern[3]
    for i in range(n):  # the diagonal counts as nonzero: a pivot that is zero at one step size is not at others
        for j in range(n):
            structure[i, j] = 1 if a[i, j] != 0.0 or i == j else 0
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
            _swap_rows(a, k, p)
            _swap_rows(structure, k, p)
        m = 0  # row k is final now: U's row k
        for j in range(k + 1, n):
            if structure[k, j]:
                m += 1
                pattern[1, k, m] = j
        pattern[1, k, 0] = m
        inv = 1.0 / a[k, k]
        a[k, k] = inv
        r = 0
        for i in range(k + 1, n):
            if structure[i, k]:
                r += 1
                pattern[2, k, r] = i
                a[i, k] *= inv
                f = a[i, k]
                for c in range(1, m + 1):
                    j = pattern[1, k, c]
                    a[i, j] -= f * a[k, j]
                    structure[i, j] = 1
        pattern[2, k, 0] = r
    for i in range(n):  # L's rows, after the last row swap
        m = 0
        for j in range(i):
            if structure[i, j]:
                m += 1
                pattern[0, i, m] = j
        pattern[0, i, 0] = m
    return True


@nb.njit(cache=True, error_model="numpy")
def lu_refactor(a, pattern):
    """Factor ``a`` in place along the ``pattern`` :func:`lu_factor` recorded for a matrix with the
    same nonzeros, with its row swaps, and keep that pattern. Returns False, with ``a`` partly
    factored, if a recorded pivot is less than ``_PIVOT_THRESHOLD`` of the largest entry of its
    column below the diagonal, or the matrix is singular."""
    n = a.shape[0]
    for k in range(n):
        p = pattern[0, k, n]
        # the largest entry of column k on and below the diagonal, among the rows that can hold a
        # nonzero there before the swap: the recorded ones (after it, row p holds the old row k)
        # and the pivot row
        big = abs(a[k, k])
        for c in range(pattern[2, k, 0] + 1):
            i = pattern[2, k, c] if c > 0 else p
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
        if big == 0.0 or abs(a[p, k]) < _PIVOT_THRESHOLD * big:
            return False
        if p != k:
            _swap_rows(a, k, p)
        m = pattern[1, k, 0]
        inv = 1.0 / a[k, k]
        a[k, k] = inv
        for r in range(1, pattern[2, k, 0] + 1):
            i = pattern[2, k, r]
            a[i, k] *= inv
            f = a[i, k]
            for c in range(1, m + 1):
                j = pattern[1, k, c]
                a[i, j] -= f * a[k, j]
    return True


@nb.njit(cache=True, error_model="numpy", inline="always")
def _swap_entries(pattern, b):
    """Apply the factorization's row swaps, in their order, to the right-hand side ``b``."""
    n = b.shape[0]
    for k in range(n):
        p = pattern[0, k, n]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp


@nb.njit(cache=True, error_model="numpy")
def lu_solve(lu, pattern, b):
    """Solve in place for the factorization and pattern of :func:`lu_factor`; ``b`` (length n) is
    overwritten."""
    n = lu.shape[0]
    _swap_entries(pattern, b)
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


@nb.njit(cache=True, error_model="numpy", inline="always")
def _row_pair(lu, pattern, factor, i, b, c):
    """Row i of a substitution with L (``factor`` 0) or U (1) for ``b`` and ``c`` side by side: each
    entry less its row's terms of the factor, in the order :func:`lu_solve` takes them."""
    s = b[i]
    r = c[i]
    for q in range(1, pattern[factor, i, 0] + 1):
        j = pattern[factor, i, q]
        s -= lu[i, j] * b[j]
        r -= lu[i, j] * c[j]
    return s, r


@nb.njit(cache=True, error_model="numpy")
def lu_solve_pair(lu, pattern, b, c):
    """Solve in place for two right-hand sides ``b`` and ``c``, each with the operations of
    :func:`lu_solve` (so bit for bit its results), interleaved."""
    n = lu.shape[0]
    _swap_entries(pattern, b)
    _swap_entries(pattern, c)
    for i in range(n):
        b[i], c[i] = _row_pair(lu, pattern, 0, i, b, c)
    for i in range(n - 1, -1, -1):
        s, r = _row_pair(lu, pattern, 1, i, b, c)
        b[i] = s * lu[i, i]
        c[i] = r * lu[i, i]
