"""Table look-up for the compiled model (piecewise linear, and piecewise cubic with the coefficients of
:func:`not_a_knot_spline`)."""

import numba as nb
import numpy as np


@nb.njit(cache=True, error_model="numpy")
def _bracket(xs, x):
    """(k, w) with x at weight w between xs[k] and xs[k + 1] (xs increasing); k = -1 below the table,
    k = len(xs) - 1 at or above its end.

    An evenly sampled table (a drive cycle, the full-load curve) is indexed directly; the index is
    checked against the table, and any other table searched: the same k either way. Searching the
    drive cycle (twice) and the full-load curve took 33 of the flow's 169 ns on FTP-75 hybrid."""
    n = xs.shape[0]
    if x <= xs[0]:
        return -1, 0.0
    if x >= xs[n - 1]:
        return n - 1, 0.0
    k = min(max(int((x - xs[0]) / (xs[n - 1] - xs[0]) * (n - 1)), 0), n - 2)
    if not xs[k] <= x < xs[k + 1]:
        k = np.searchsorted(xs, x, side="right") - 1
    return k, (x - xs[k]) / (xs[k + 1] - xs[k])


@nb.njit(cache=True, error_model="numpy")
def _at(ys, k, w):
    """The table's value at the bracket (k, w) of :func:`_bracket`, held constant outside it."""
    if k < 0:
        return ys[0]
    if k >= ys.shape[0] - 1:
        return ys[ys.shape[0] - 1]
    return ys[k] + w * (ys[k + 1] - ys[k])


@nb.njit(cache=True, error_model="numpy")
def interp_linear(xs, ys, x):
    """Linear interpolation in the table (xs increasing), held constant outside it."""
    k, w = _bracket(xs, x)
    return _at(ys, k, w)


@nb.njit(cache=True, error_model="numpy", inline="always")
def cycle_reference(cycle, t):
    """Reference speed [m/s] and road angle [rad] at time t [s], linear between samples.

    ``cycle`` is the (3, n) array of sample times, speeds and road angles; held outside its span.
    """
    k, w = _bracket(cycle[0], t)
    return _at(cycle[1], k, w), _at(cycle[2], k, w)


@nb.njit(cache=True, error_model="numpy")
def _interval(xs, x):
    """k with xs[k] <= x < xs[k + 1], clamped to 0 .. len(xs) - 2 (xs increasing, a tuple or an array)."""
    k = 0
    while k < len(xs) - 2 and x >= xs[k + 1]:
        k += 1
    return k


@nb.njit(cache=True, error_model="numpy")
def interp_linear_short(xs, ys, x):
    """Linear interpolation in a short table (tuples), held constant outside it."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[len(xs) - 1]:
        return ys[len(ys) - 1]
    k = _interval(xs, x)
    return ys[k] + (x - xs[k]) / (xs[k + 1] - xs[k]) * (ys[k + 1] - ys[k])


@nb.njit(cache=True, error_model="numpy")
def interp_piecewise_cubic(breaks, coefficients, x):
    """Piecewise cubic c0 s^3 + c1 s^2 + c2 s + c3 with s = x - breaks[k] on [breaks[k], breaks[k + 1]];
    ``coefficients`` holds (c0, c1, c2, c3) of each interval in turn (scipy's PPoly.c, transposed and
    flattened); x is clamped to the breaks."""
    x = min(max(x, breaks[0]), breaks[len(breaks) - 1])
    k = _interval(breaks, x)
    s = x - breaks[k]
    return ((coefficients[4 * k] * s + coefficients[4 * k + 1]) * s + coefficients[4 * k + 2]) * s + coefficients[4 * k + 3]


def not_a_knot_spline(x, y) -> tuple[float, ...]:
    """Coefficients of the cubic spline through (x, y) with the not-a-knot end conditions (MATLAB's
    ``spline``), for :func:`interp_piecewise_cubic`: (c0, c1, c2, c3) of each interval in turn, as
    scipy's ``CubicSpline(x, y, bc_type="not-a-knot").c`` transposed and flattened. ``x`` increasing,
    at least 4 points.

    The spline's slopes s solve the tridiagonal system of continuous second derivatives at the
    interior knots, closed by a continuous third derivative at the second and the last but one."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    n = x.shape[0]
    if n < 4 or y.shape != x.shape or not np.all(np.diff(x) > 0.0):
        raise ValueError(f"a not-a-knot spline needs at least 4 points with increasing x, got x = {x.tolist()}")
    h = np.diff(x)
    slope = np.diff(y) / h
    a = np.zeros((n, n))
    b = np.zeros(n)
    for i in range(1, n - 1):  # continuous second derivative at knot i
        a[i, i - 1], a[i, i], a[i, i + 1] = h[i], 2.0 * (h[i - 1] + h[i]), h[i - 1]
        b[i] = 3.0 * (h[i] * slope[i - 1] + h[i - 1] * slope[i])
    d = x[2] - x[0]  # continuous third derivative at knot 1 ...
    a[0, 0], a[0, 1] = h[1], d
    b[0] = ((h[0] + 2.0 * d) * h[1] * slope[0] + h[0] ** 2 * slope[1]) / d
    d = x[-1] - x[-3]  # ... and at knot n - 2
    a[-1, -2], a[-1, -1] = d, h[-2]
    b[-1] = (h[-1] ** 2 * slope[-2] + (2.0 * d + h[-1]) * h[-2] * slope[-1]) / d
    s = np.linalg.solve(a, b)
    t = (s[:-1] + s[1:] - 2.0 * slope) / h
    coefficients = np.stack([t / h, (slope - s[:-1]) / h - t, s[:-1], y[:-1]], axis=1)
    return tuple(float(c) for c in coefficients.ravel())
