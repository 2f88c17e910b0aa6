"""The parked driveline in closed form against the flow integrated step by step, its energy against the
shafts' stored energy, and whole runs against the same runs with the parked driveline held still."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hybrid_hev as hh
from hybrid_hev.layout import D_HELD, N_STATE, X_E_DAMP, X_PHI_D, X_PHI_P, X_W_EM, X_W_F, X_W_IN, X_W_T, X_W_W
from hybrid_hev.model import evaluate, is_parked
from hybrid_hev.parked_driveline import PARKED_STATES, ParkedDriveline
from hybrid_hev.simulate import Simulation


@pytest.fixture(scope="module")
def parked():
    """A simulation stopped at the start of its first parked stretch after driving (FTP-75, t = 125.6 s)."""
    sim = Simulation(hh.load_cycle("ftp75"), hh.load_vehicle().replace(**{"supervisor.ecms_lambda": 2.4}), "hybrid")
    while True:
        sim._settle()
        if sim.t > 100.0 and is_parked(sim.d):
            return sim
        sim._advance()


def _flow_unparked(sim, chain):
    """The flow's rates of the four states and its damping loss [W], the car free but the wheels at rest
    and the other damped bodies still (the loss is then these states' alone)."""
    d = sim.d.copy()
    d[D_HELD] = 0
    x = sim.x.copy()
    x[[X_W_W, X_W_IN, X_W_EM]] = 0.0
    x[PARKED_STATES] = chain
    dxdt = np.zeros(N_STATE)
    evaluate(sim.t, x, d, sim.q, sim.p_record, sim.cycle_data, dxdt, np.zeros(16), np.zeros(16))
    return dxdt[PARKED_STATES], dxdt[X_E_DAMP]


def test_the_stop_leaves_the_shafts_twisted_and_the_flow_holds_them_still(parked):
    x = parked.x
    assert abs(x[X_PHI_D]) > 1e-3  # the twist the stop left (about 15 N m)
    dxdt = np.zeros(N_STATE)
    evaluate(parked.t, x, parked.d, parked.q, parked.p_record, parked.cycle_data, dxdt, np.zeros(16), np.zeros(16))
    assert np.all(dxdt[PARKED_STATES] == 0.0)
    rates, _ = _flow_unparked(parked, x[PARKED_STATES])
    assert np.abs(rates).max() > 1.0  # unparked they move


def test_the_closed_form_follows_the_flow_integrated_step_by_step(parked):
    x0 = parked.x[PARKED_STATES].copy()
    modes = ParkedDriveline(parked)

    def rhs(t, y):
        rates, loss = _flow_unparked(parked, y[:4])
        return np.append(rates, loss)

    times = np.array([0.01, 0.1, 0.5, 2.0, 5.0, 12.0])
    sol = solve_ivp(rhs, (0.0, times[-1]), np.append(x0, 0.0), method="Radau", rtol=1e-11, atol=1e-13,
                    t_eval=times)
    assert sol.success
    rows = np.zeros((times.shape[0], N_STATE))
    rows[:, X_E_DAMP] = 5.0  # the losses so far: the dissipated energy is added to them
    modes.advance(parked.t, np.where(np.isin(np.arange(N_STATE), PARKED_STATES), parked.x, 0.0),
                  parked.t + times, rows)
    scale = np.abs(sol.y[:4]).max(axis=1)
    np.testing.assert_allclose(rows[:, PARKED_STATES].T / scale[:, None], sol.y[:4] / scale[:, None], atol=1e-7)
    np.testing.assert_allclose(rows[:, X_E_DAMP] - 5.0, sol.y[4], rtol=1e-7, atol=1e-12)
    # the ringing mode: 5.5 Hz, amplitude down by exp(-0.64 / s)
    lam = modes.rates[np.argmax(np.abs(modes.rates.imag))]
    assert lam.imag / (2 * np.pi) == pytest.approx(5.5, abs=0.1) and lam.real == pytest.approx(-0.64, abs=0.02)


def test_the_damping_takes_what_the_shafts_stored(parked):
    """Energy in the shafts and bodies (eq. 2.2, 2.11-2.13): what is gone from them is what the
    damping dissipated."""
    p = parked.p

    def stored(x):
        return 0.5 * (p.gearbox_output_body_inertias_kgm2[0] * x[X_W_T] ** 2
                      + p.final_drive_inertia_kgm2 * x[X_W_F] ** 2
                      + p.propeller_shaft_stiffness_nm_per_rad * x[X_PHI_P] ** 2
                      + p.drive_shaft_stiffness_nm_per_rad * x[X_PHI_D] ** 2)

    modes = ParkedDriveline(parked)
    times = parked.t + np.array([0.05, 1.0, 30.0])
    rows = np.tile(parked.x, (times.shape[0], 1))
    modes.advance(parked.t, parked.x, times, rows)
    dissipated = rows[:, X_E_DAMP] - parked.x[X_E_DAMP]
    assert stored(parked.x) > 1e-3
    for row, e in zip(rows, dissipated):
        assert e + stored(row) == pytest.approx(stored(parked.x), rel=1e-9)
    assert stored(rows[-1]) < 1e-8 * stored(parked.x)  # rung out after 30 s


@pytest.mark.parametrize("strategy", ["hybrid", "ice"])
def test_a_run_puts_the_parked_shafts_where_the_closed_form_takes_them(strategy):
    """The trace rows of each stop follow the closed form from the state the stop began with, and the
    twist rings out, so the car launches from the rung-down shafts."""
    lam = {"ecms_lambda": 2.4} if strategy == "hybrid" else {}
    r = hh.simulate("udds", strategy=strategy, **lam)
    sim = Simulation(hh.load_cycle("udds"), hh.load_vehicle(), strategy)
    modes = ParkedDriveline(sim)
    t = r.trace["t_s"]
    x = np.column_stack([r.trace[c] for c in ("w_t_rad_s", "phi_p_rad", "w_f_rad_s", "phi_d_rad")])
    stops = [(a, b) for a, b in zip(r.events, r.events[1:]) if a.label == "neutral at standstill"]
    assert len(stops) >= 5
    for start, end in stops:
        inside = (t > start.t) & (t < end.t)
        rows = np.tile(start.state, (inside.sum(), 1))
        modes.advance(start.t, start.state, t[inside], rows)
        np.testing.assert_allclose(x[inside], rows[:, PARKED_STATES], rtol=0, atol=1e-12)
        last = np.tile(start.state, (1, 1))
        modes.advance(start.t, start.state, np.array([end.t]), last)  # the state the launch starts from
        np.testing.assert_allclose(end.state_before[PARKED_STATES], last[0, PARKED_STATES], rtol=0, atol=1e-12)
        if end.t - start.t > 10.0:  # rung out: the envelope falls by exp(-0.64 / s)
            twist = np.abs(x[inside, 3])
            assert twist[t[inside] > end.t - 1.0].max() < 0.05 * twist[t[inside] < start.t + 1.0].max()
