"""The parked driveline in closed form.

With the car held by the brakes and the gearbox in neutral (:func:`hybrid_hev.model.is_parked`), the
gearbox output shaft, the propeller shaft, the final drive and the drive shaft hang on the drive shaft
against the held wheels. The twist they carried into the stop rings out at 5.5 Hz with a damping ratio
of 0.019 (eq. 2.11-2.13 with the damping of thesis Table 2.2) for ten seconds or more, and the error
control would follow it down to its absolute tolerance. No other state and no guard reads these four
states there, and their equations are linear: x' = A x, with the damping losing x^T D x watts.

So the flow holds them still while parked and leaves their damping out of the losses, and after each
parked stretch the simulation puts them where the linear system takes them, x(t) = exp(A t) x(0), with
the energy their damping dissipated, the integral of x^T D x, added to the damping losses. Both come
from the modes of A: with A = V diag(lam) V^-1 and c = V^-1 x(0),

    x(t) = V (c exp(lam t)),    E(t) = sum_kl (V^T D V)_kl c_k c_l (exp((lam_k + lam_l) t) - 1) / (lam_k + lam_l).

A and D are read off the flow itself, unparked, at unit states (exact: the flow is linear in these
states and its damping loss quadratic), so there is one statement of the physics.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .layout import D_HELD, N_STATE, X_E_DAMP, X_PHI_D, X_PHI_P, X_W_EM, X_W_F, X_W_IN, X_W_T, X_W_W
from .model import evaluate

__all__ = ["PARKED_STATES", "ParkedDriveline", "parked_driveline"]

PARKED_STATES = np.array([X_W_T, X_PHI_P, X_W_F, X_PHI_D])  # output shaft, propeller, final drive, drive shaft
_BUILT: dict[bytes, "ParkedDriveline"] = {}  # by parameter record: the modes depend on the parameters alone
_KEEP = 32


def parked_driveline(sim) -> "ParkedDriveline":
    """The parked driveline of ``sim``'s parameters (built at its first stop, kept for later runs of
    the same parameters)."""
    key = sim.p_record.tobytes()
    if key not in _BUILT:
        if len(_BUILT) >= _KEEP:
            _BUILT.pop(next(iter(_BUILT)))
        _BUILT[key] = ParkedDriveline(sim)
    return _BUILT[key]


class ParkedDriveline:
    """The modes of the parked driveline of a simulation's vehicle and the propagation along them."""

    def __init__(self, sim):
        d = sim.d.copy()
        d[D_HELD] = 0  # the same equations for these states, not held still
        base = sim.x.copy()  # with every other damped body at rest: the loss is these states' alone
        base[[X_W_W, X_W_IN, X_W_EM]] = 0.0
        base[PARKED_STATES] = 0.0
        n = PARKED_STATES.shape[0]
        unit = np.eye(n)

        def rates(chain):
            x = base.copy()
            x[PARKED_STATES] = chain
            dxdt, sig, aux = np.zeros(N_STATE), np.zeros(16), np.zeros(16)
            evaluate(sim.t, x, d, sim.q, sim.p_record, sim.cycle_data, dxdt, sig, aux)
            return dxdt[PARKED_STATES], dxdt[X_E_DAMP]

        f0, p0 = rates(np.zeros(n))
        columns = [rates(unit[j]) for j in range(n)]
        a = np.column_stack([f - f0 for f, _ in columns])
        loss = np.array([p - p0 for _, p in columns])
        q = np.diag(loss)
        for j in range(n):
            for i in range(j):
                q[i, j] = q[j, i] = 0.5 * (rates(unit[i] + unit[j])[1] - p0 - loss[i] - loss[j])
        self.rates, self.vectors = np.linalg.eig(a)  # of A [1/s and rad/s per rad]; D is q [W per unit state squared]
        self._inverse = np.linalg.inv(self.vectors)
        self._loss_modes = self.vectors.T @ q @ self.vectors

    def advance(self, t0: float, x0: np.ndarray, ts: np.ndarray, xs: np.ndarray) -> None:
        """Rows ``xs`` (2-D, at times ``ts``) of a parked stretch that began at (t0, x0), integrated
        with the four states held still: set them where the linear system took them, and add the
        energy their damping dissipated to the damping losses."""
        _advance(self.rates, self.vectors, self._inverse, self._loss_modes, t0, x0, ts, xs)


@nb.njit(cache=True, error_model="numpy")
def _advance(rates, vectors, inverse, loss_modes, t0, x0, ts, xs):
    """:meth:`ParkedDriveline.advance`, compiled."""
    n = rates.shape[0]
    c = np.zeros(n, dtype=np.complex128)  # the modes at t0
    for k in range(n):
        for j in range(n):
            c[k] += inverse[k, j] * x0[PARKED_STATES[j]]
    growth = np.empty(n, dtype=np.complex128)
    for r in range(ts.shape[0]):
        dt = ts[r] - t0
        for k in range(n):
            growth[k] = np.exp(rates[k] * dt)
        for i in range(n):
            s = 0.0j
            for k in range(n):
                s += vectors[i, k] * c[k] * growth[k]
            xs[r, PARKED_STATES[i]] = s.real
        e = 0.0j
        for k in range(n):
            for m in range(n):
                pair = rates[k] + rates[m]
                integral = dt if pair == 0.0 else (growth[k] * growth[m] - 1.0) / pair
                e += loss_modes[k, m] * c[k] * c[m] * integral
        xs[r, X_E_DAMP] += e.real
