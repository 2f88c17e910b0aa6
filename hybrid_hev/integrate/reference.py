"""Reference path: the same compiled flow and guards advanced by ``scipy.integrate.solve_ivp``.

It exists to cross-check the compiled integrator: a different method (scipy's LSODA with its own
event location), the same model and the same guard semantics (an edge fires when its
guard becomes positive; one positive at the restart point waits for a fresh crossing).
"""

from __future__ import annotations

import numpy as np

from ..layout import (N_DYNAMIC, N_STATE, X_CO_ENGINE_OUT, X_CO_TAILPIPE, X_DISTANCE, X_FUEL, X_HC_ENGINE_OUT,
                      X_HC_TAILPIPE, X_NOX_ENGINE_OUT, X_NOX_TAILPIPE)
from ..model import evaluate
from .rosenbrock import STATUS_BUFFER, STATUS_EVENT, STATUS_STOP, guard_values


# LSODA (Adams / BDF with automatic stiffness switching). Radau was tried first: on launches that slip
# with the slip speed reversing, its Newton iteration converged to spurious branches (the car rolled
# backwards in FTP-75 ICE at t = 1255 s), which LSODA does not.
_METHOD = "LSODA"
_QUADRATURE_ATOL = np.full(N_STATE - N_DYNAMIC, 0.1)  # energies [J]
_QUADRATURE_ATOL[X_FUEL - N_DYNAMIC] = 1e-7            # fuel [kg]
_QUADRATURE_ATOL[X_DISTANCE - N_DYNAMIC] = 1e-3        # distance [m]
_QUADRATURE_ATOL[[k - N_DYNAMIC for k in (X_CO_ENGINE_OUT, X_NOX_ENGINE_OUT, X_HC_ENGINE_OUT, X_CO_TAILPIPE,
                                          X_NOX_TAILPIPE, X_HC_TAILPIPE)]] = 1e-9  # emitted masses [kg]
# a stretch returns for more output rows once fewer than _HEADROOM_ROWS are left (the samples of one
# interval between breakpoints must fit); it asks for OUTPUT_ROWS free rows
_HEADROOM_ROWS = 1000
OUTPUT_ROWS = 2 * _HEADROOM_ROWS


def _past_root(event, dense, t_root, t_max):
    """The first time after the located root where the guard is strictly positive, on the dense
    output (as the compiled path guarantees), and the state there."""
    step = 1e-12
    t = t_root
    while event(t, dense(t)) <= 0.0 and t < t_max:
        t = min(t_root + step, t_max)
        step *= 2.0
    return t, dense(t)


def advance_reference(sim, g_index, g_sign, g_thr, g_nterm, out_t, out_x):
    """Advance ``sim`` from its current (t, x) like :func:`rosenbrock.advance`; same return tuple."""
    from scipy.integrate import solve_ivp  # here, not at import: the fast path never needs scipy
    o = sim.options
    d, q, params, data = sim.d, sim.q, sim.p_record, sim.cycle_data
    dxdt = np.zeros(N_STATE)
    sig = np.zeros(16)
    aux = np.zeros(16)
    no_aux = np.zeros(0)  # an empty aux asks the flow for the guard signals alone
    g = np.zeros(g_nterm.shape[0])
    evals = 0

    def rhs(t, x):
        nonlocal evals
        evals += 1
        evaluate(t, x, d, q, params, data, dxdt, sig, aux)
        return dxdt.copy()

    def make_event(k):
        def event(t, x):
            evaluate(t, x, d, q, params, data, dxdt, sig, no_aux)
            guard_values(sig, g_index, g_sign, g_thr, g_nterm, g)
            return g[k]
        event.terminal = True
        event.direction = 1.0
        return event

    events = [make_event(k) for k in range(g_nterm.shape[0])]
    t, x = sim.t, sim.x.copy()
    out_next, n_out, steps = sim._out_next, 0, 0
    # quadratures get honest absolute tolerances here (a huge one spoils scipy's numerical Jacobian)
    atol = np.concatenate([sim._atol, _QUADRATURE_ATOL])
    while t < sim.t_end:
        armed = np.array([event(t, x) <= 0.0 for event in events])  # positive at the start: waits to cross
        k = np.searchsorted(sim.breaks, t, side="right")
        t1 = min(sim.breaks[k], sim.t_end) if k < sim.breaks.shape[0] else sim.t_end
        grid = np.arange(out_next, t1, o.output_step_s) if out_next < t1 else np.empty(0)
        grid = grid[(grid >= t) & (grid < t1)]
        sol = solve_ivp(rhs, (t, t1), x, method=_METHOD, rtol=o.rtol, atol=atol, max_step=o.max_step_s,
                        events=events or None, t_eval=np.append(grid, t1), dense_output=bool(events))
        if sol.status == -1:
            raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
        steps += max(1, sol.nfev // 6)
        fired, t_event = -1, np.inf
        for j, te in enumerate(sol.t_events or ()):
            if te.size and te[0] < t_event:
                t_event, fired = te[0], j
        ys = np.asarray(sol.y).reshape(N_STATE, -1)
        for tj, xj in zip(sol.t, ys.T):
            if tj >= t1 or tj > t_event:
                break
            out_t[n_out] = tj
            out_x[n_out] = xj
            n_out += 1
            out_next = tj + o.output_step_s
        if fired >= 0:
            t_event, x_event = _past_root(events[fired], sol.sol, t_event, t1)
            # of the guards positive there (and armed, or crossed in this solve), the first listed (highest
            # priority) wins, as on the compiled path: guards that share the crossing term cross together
            fired = min(j for j, te in enumerate(sol.t_events)
                        if (armed[j] or te.size) and events[j](t_event, x_event) > 0.0)
            return STATUS_EVENT, t_event, x_event, fired, 1e-3, n_out, out_next, steps, 0, evals
        t, x = t1, ys[:, -1].copy()
        if n_out > out_t.shape[0] - _HEADROOM_ROWS:
            return STATUS_BUFFER, t, x, -1, 1e-3, n_out, out_next, steps, 0, evals
    return STATUS_STOP, t, x, -1, 1e-3, n_out, out_next, steps, 0, evals
