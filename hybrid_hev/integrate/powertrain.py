"""The Rosenbrock integrator bound to the powertrain flow: one compiled entry point, cached on disk.

:func:`rosenbrock.advance` is generic: it takes the flow as an argument, as ``solve_ivp`` takes ``fun``.
numba cannot cache a function whose arguments include a compiled function, so this module calls it
with :func:`hybrid_hev.model.evaluate` as a global reference: the entry point takes only arrays,
numbers and the parameter record, and numba caches it (with the integrator and the flow compiled into
it). :mod:`hybrid_hev.compile_cache` keeps that cache from going stale.
"""

import numba as nb

from ..model import evaluate
from . import rosenbrock


@nb.njit(cache=True, error_model="numpy")
def advance(t0, x0, t_stop, d, q, p, data, breaks, g_index, g_sign, g_thr, g_nterm, rtol, atol, n_dyn, h_init,
            h_max, guard_dt, event_tol, jac_every, out_dt, out_next, out_t, out_x, out_n0):
    """:func:`rosenbrock.advance` of :func:`hybrid_hev.model.evaluate`; same arguments after the model,
    same return tuple."""
    return rosenbrock.advance(evaluate, t0, x0, t_stop, d, q, p, data, breaks, g_index, g_sign, g_thr, g_nterm,
                              rtol, atol, n_dyn, h_init, h_max, guard_dt, event_tol, jac_every, out_dt, out_next,
                              out_t, out_x, out_n0)
