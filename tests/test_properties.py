"""Property-based tests (hypothesis): random but plausible drive cycles, initial SOC and perturbed
vehicle parameters, and the invariants every run must keep whatever the input.

A cycle is a standstill followed by accelerate, cruise, brake and stop segments: accelerations
within +-3 m/s^2, speeds up to 130 km/h, ending at rest. The hybrid runs with a fixed ECMS lambda
(calibration would multiply the cost by up to 12). Examples are derandomized, so that every run of
the suite draws the same ones.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hybrid_hev as hh
from hybrid_hev.drive_cycle import DriveCycle
from hybrid_hev.inspect import TABLE_2_3
from hybrid_hev.layout import X_SOC, X_W_E
from hybrid_hev.result import LEDGER_SUPPLIED

MAX_SPEED_MPS = 130.0 / 3.6
MAX_ACCELERATION_MPS2 = 3.0
MIN_ACCELERATION_MPS2 = 0.8     # a gentler ramp to 130 km/h would last over 45 s
ECMS_LAMBDA = 2.6               # about the calibrated value of every bundled cycle (docs/validation.md)
RESIDUAL_LIMIT_PCT = 0.1
# an engine idling at standstill does no net work: its ledger is integration error, which scales with the
# tolerance (1 J at rtol 1e-5; 6 J on a 6 s creep at rtol 1e-4)
RESIDUAL_FLOOR_J = 1e5 * hh.SimulationOptions.rtol
POINT_KINDS = ("engine_start", "engine_stop")

PROPERTY_SETTINGS = settings(deadline=None, derandomize=True, database=None, print_blob=True,
                             suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@st.composite
def drive_cycles(draw, max_segments: int = 5) -> DriveCycle:
    """Standstill, then up to ``max_segments`` of accelerate / cruise / brake / stop, then brake to rest."""
    t, v = draw(st.floats(1.0, 5.0)), 0.0
    times, speeds = [0.0, t], [0.0, 0.0]

    def ramp_to(target: float, accel: float) -> None:
        nonlocal t, v
        t += max(abs(target - v) / accel, 0.5)
        v = target
        times.append(t)
        speeds.append(v)

    def hold(duration: float) -> None:
        nonlocal t
        t += duration
        times.append(t)
        speeds.append(v)

    for _ in range(draw(st.integers(1, max_segments))):
        kind = draw(st.sampled_from(("accelerate", "cruise", "brake", "stop")))
        if kind == "accelerate" and v < MAX_SPEED_MPS - 1.0:
            ramp_to(draw(st.floats(v + 1.0, MAX_SPEED_MPS)),
                    draw(st.floats(MIN_ACCELERATION_MPS2, MAX_ACCELERATION_MPS2)))
        elif kind == "cruise" and v > 0.0:
            hold(draw(st.floats(2.0, 20.0)))
        elif kind == "brake" and v > 1.0:
            ramp_to(draw(st.floats(0.0, v - 1.0)), draw(st.floats(MIN_ACCELERATION_MPS2, MAX_ACCELERATION_MPS2)))
        elif kind == "stop":
            if v > 0.0:
                ramp_to(0.0, draw(st.floats(MIN_ACCELERATION_MPS2, MAX_ACCELERATION_MPS2)))
            hold(draw(st.floats(1.0, 10.0)))
    if v > 0.0:
        ramp_to(0.0, draw(st.floats(MIN_ACCELERATION_MPS2, MAX_ACCELERATION_MPS2)))
    hold(3.0)
    return DriveCycle("random", np.array(times), np.array(speeds), np.zeros(len(times)), "hypothesis", ())


@st.composite
def vehicles(draw) -> hh.VehicleParameters:
    """The bundled vehicle with initial SOC in [0.2, 0.8] and mass, drag, rolling resistance and
    clutch capacities perturbed by up to +-15 %."""
    v = hh.load_vehicle()
    scale = {key: draw(st.floats(0.85, 1.15)) for key in (
        "vehicle.mass_kg", "vehicle.drag_coefficient", "vehicle.rolling_resistance", "clutch.hybrid.max_torque_nm",
        "clutch.conventional.max_torque_nm")}
    changes = {key: factor * _get(v, key) for key, factor in scale.items()}
    changes["battery.initial_soc"] = draw(st.floats(0.2, 0.8))
    changes["supervisor.ecms_lambda"] = ECMS_LAMBDA
    return v.replace(**changes)


def _get(obj, dotted: str) -> float:
    for name in dotted.split("."):
        obj = getattr(obj, name)
    return obj


def _run(cycle: DriveCycle, vehicle: hh.VehicleParameters, strategy: str) -> hh.Result:
    return hh.Result.from_simulation(hh.Simulation(cycle, vehicle, strategy).run())


def check_invariants(r: hh.Result, strategy: str) -> None:
    trace = r.trace
    # no NaN or infinity anywhere in the trace, nor in the ledger
    for name in trace.columns:
        assert np.all(np.isfinite(trace[name])), name
    assert all(np.isfinite(v) for v in r.energy_j.values())
    # SOC stays physical
    soc = trace["soc"]
    assert np.all((soc >= 0.0) & (soc <= 1.0))
    # the clutch substate is one the mode allows (Table 2.3: clutch-off modes keep it open)
    clutch_on = np.array([TABLE_2_3[int(m)].clutch_on for m in trace["mode"]])
    assert np.all(trace["clutch"][~clutch_on] == 0), "clutch not open in a clutch-off mode"
    automaton = hh.build_automaton(strategy)
    for e in r.events:
        if e.kind in ("mode", "clutch"):
            for location in (e.source, e.target):
                mode, clutch = location.rsplit("/", 1)
                assert TABLE_2_3[automaton.modes[mode].number].clutch_on or clutch == "open", (e.t, location)
    # events are ordered in time; transitions at one instant form a chain, each starting from the
    # state the previous one left; an engine start or stop follows the transition whose reset did it
    events = list(r.events)
    times = np.array([e.t for e in events])
    assert np.all(np.diff(times) >= 0.0)
    transitions = [e for e in events if e.kind not in POINT_KINDS]
    for a, b in pairwise(transitions):
        if a.t == b.t:
            np.testing.assert_array_equal(b.state_before, a.state)
    for cause, point in pairwise(events):
        if point.kind in POINT_KINDS:
            assert cause.kind == "mode" and cause.t == point.t, (point.t, point.kind, cause.kind)
            running = point.state[X_W_E] > 0.0
            assert running == (point.kind == "engine_start") and point.state_before[X_W_E] != point.state[X_W_E]
    # couplings in the result are the lock-up records in the log
    lockups = r.events.lockups()
    assert r.clutch_couplings == len(r.couplings) == len(lockups)
    assert [c.lock_time_s for c in r.couplings] == [e.t for e in lockups]
    # the energy ledger closes
    supplied = sum(abs(r.energy_j[k]) for k in LEDGER_SUPPLIED)
    assert abs(r.energy_residual_j) < max(RESIDUAL_LIMIT_PCT / 100.0 * supplied, RESIDUAL_FLOOR_J), r.energy_j


@settings(PROPERTY_SETTINGS, max_examples=120)
@given(cycle=drive_cycles(), vehicle=vehicles())
def test_hybrid_invariants(cycle, vehicle):
    check_invariants(_run(cycle, vehicle, "hybrid"), "hybrid")


@settings(PROPERTY_SETTINGS, max_examples=50)
@given(cycle=drive_cycles(), vehicle=vehicles())
def test_conventional_car_invariants(cycle, vehicle):
    r = _run(cycle, vehicle, "ice")
    check_invariants(r, "ice")
    assert r.soc_final == r.soc_initial


@settings(PROPERTY_SETTINGS, max_examples=30)
@given(cycle=drive_cycles(max_segments=3), vehicle=vehicles())
def test_electric_invariants(cycle, vehicle):
    """The electric car may run its battery flat on a random cycle; then it must say so, truly."""
    sim = hh.Simulation(cycle, vehicle, "electric")
    try:
        sim.run()
    except hh.SimulationError as err:
        assert "battery is depleted" in str(err)
        assert sim.x[X_SOC] <= 0.0
        return
    r = hh.Result.from_simulation(sim)
    check_invariants(r, "electric")
    assert r.fuel_kg == 0.0


@settings(PROPERTY_SETTINGS, max_examples=25)
@given(cycle=drive_cycles(max_segments=3), vehicle=vehicles(), strategy=st.sampled_from(hh.STRATEGIES))
def test_rerun_is_bit_identical(cycle, vehicle, strategy):
    def run():
        sim = hh.Simulation(cycle, vehicle, strategy)
        try:
            return sim.run()
        except hh.SimulationError:
            return sim

    first, again = run(), run()
    np.testing.assert_array_equal(again.x, first.x)
    assert [(e.t, e.kind, e.source, e.target, e.label, e.energy_j) for e in again.log] == \
           [(e.t, e.kind, e.source, e.target, e.label, e.energy_j) for e in first.log]
    for a, b in zip(again.log, first.log):
        np.testing.assert_array_equal(a.state, b.state)
    for rows_a, rows_b in zip(again.rows(), first.rows()):
        np.testing.assert_array_equal(rows_a, rows_b)


def test_engine_start_is_logged_after_the_transition_that_starts_it():
    """Regression (found by test_hybrid_invariants): the engine-start record came before the mode
    transition whose reset started the engine, with the running engine as its state before."""
    cycle = DriveCycle("standing", [0.0, 4.0, 7.0], [0.0] * 3, [0.0] * 3, "synthetic", ())
    vehicle = hh.load_vehicle().replace(**{"battery.initial_soc": 0.25, "supervisor.ecms_lambda": ECMS_LAMBDA})
    log = hh.Simulation(cycle, vehicle, "hybrid").run().log
    first, second = log[0], log[1]
    assert (first.kind, first.target, second.kind) == ("mode", "standstill_charging/open", "engine_start")
    assert first.t == second.t == 0.0
    assert second.state_before[X_W_E] == 0.0 < second.state[X_W_E]


def test_sticking_slip_below_the_decouple_speed_locks():
    """Regression (found by test_conventional_car_invariants in a heavier car; with the mean value engine
    reproduced by the bundled car crawling at up to 6 km/h in first gear): the engine, held above idle by
    slipping, met a slip that friction drove back to zero from both sides below the decouple speed. The
    slip reversed every 30-60 us until ChatteringError; now the second reversal within the stiction
    window locks the clutch."""
    cycle = DriveCycle("crawl", [0.0, 1.0, 4.0, 11.0, 14.0], [0.0, 0.0, 6.0 / 3.6, 0.0, 0.0], [0.0] * 5,
                       "synthetic", ())
    r = _run(cycle, hh.load_vehicle(), "ice")
    labels = [e.label for e in r.events]
    assert "lock-up (sticking above idle)" in labels
    assert labels.count("slip reversal (engine held above idle)") == 1
    assert labels.index("slip reversal (engine held above idle)") < labels.index("lock-up (sticking above idle)")
    check_invariants(r, "ice")
