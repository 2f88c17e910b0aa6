"""The chattering (Zeno) guard on a deliberately broken hysteresis.

The accelerator counts as pressed above ``traction_on_n`` and as released below ``traction_off_n``;
the loader insists on off < on. Built past the loader with off > on, a demand between the two makes
both edges true at once: 'accelerator' and 'pedals released' fire back and forth at one instant.
The guard must stop that run at the first such instant, naming the edges, the time and the state.
"""

import dataclasses

import numpy as np
import pytest

import hybrid_hev as hh
from hybrid_hev.drive_cycle import DriveCycle
from hybrid_hev.layout import X_SOC

# 2 s standing, then 0 -> 54 km/h in 10 s and a cruise: the driver's demand ramps up through the band
LAUNCH = DriveCycle("launch", [0.0, 2.0, 12.0, 40.0], [0.0, 0.0, 15.0, 15.0], [0.0] * 4, "synthetic", ())
INVERTED = {"traction_on_n": 50.0, "traction_off_n": 100.0}   # [N]


def _inverted_hysteresis() -> hh.VehicleParameters:
    v = hh.load_vehicle().replace(**{"supervisor.ecms_lambda": 2.6})
    return dataclasses.replace(v, supervisor=dataclasses.replace(v.supervisor, **INVERTED))


def _run(options: hh.SimulationOptions | None = None):
    sim = hh.Simulation(LAUNCH, _inverted_hysteresis(), "hybrid", options or hh.SimulationOptions())
    with pytest.raises(hh.ChatteringError) as info:
        sim.run()
    return sim, str(info.value)


def test_the_loader_refuses_the_inverted_hysteresis():
    with pytest.raises(hh.ParameterError, match="traction_off_n must be below supervisor.traction_on_n"):
        hh.load_vehicle().replace(**{"supervisor.traction_off_n": 100.0})


def test_the_same_launch_with_the_bundled_hysteresis_does_not_chatter():
    sim = hh.Simulation(LAUNCH, hh.load_vehicle().replace(**{"supervisor.ecms_lambda": 2.6}), "hybrid").run()
    assert sim.t == LAUNCH.time_s[-1]
    assert len(sim.log) < 50


def test_inverted_hysteresis_raises_chattering_error_naming_edges_time_and_state():
    sim, message = _run()
    limit = hh.SimulationOptions().zeno_events
    # raised at the first instant the demand enters the band, long before the launch ramp ends ...
    assert sim.t < LAUNCH.time_s[1]
    assert message.startswith(f"t = {sim.t:.6f} s: {limit} transitions within 0.00e+00 s")
    # ... after the limit and not many more events: the run neither hangs nor crawls
    assert limit < len(sim.log) <= limit + 5
    assert len({e.t for e in sim.log[-limit:]}) == 1
    # the two edges of the broken hysteresis, by location and label
    assert "electric/open -> coasting/open [pedals released]" in message
    assert "coasting/open -> electric/open [accelerator]" in message
    # the state: location, speed, shaft speeds and SOC at that instant
    location = sim.automaton.location_of("powertrain", sim.d)
    assert f"state: {location}, v = " in message
    assert f"SOC = {sim.x[X_SOC]:.4f}" in message
    assert np.isfinite(sim.x).all()


def test_instant_limit_applies_when_the_zeno_window_is_looser():
    """With the Zeno limit out of reach, the transitions-at-one-instant limit stops the same loop."""
    options = hh.SimulationOptions(zeno_events=10 ** 6, max_instant_events=40)
    sim, message = _run(options)
    assert "more than 40 transitions without time advancing" in message
    assert "pedals released" in message and "accelerator" in message
    assert "state: " in message and "SOC = " in message
    assert sim.t < LAUNCH.time_s[1]
    assert len(sim.log) <= 40 + 2


@pytest.mark.parametrize("torque_nm", [30.0, 60.0])
def test_a_clutch_at_its_limit_slips_at_capacity_instead_of_locking_and_breaking_away(torque_nm):
    """A conventional clutch far below the engine's torque (30 and 60 N m against about 170 N m) on
    EUDC and the first 300 s of FTP-75: a slip closed near T_fmax while the driveline rang, so a lock
    that held at the crossing broke away within microseconds, 100 times in 10 ms (ChatteringError).
    With the lock hysteresis the clutch locks only with the torque to stay locked 5 % below T_fmax,
    and otherwise slips on: the runs finish and the energy ledger closes. Some locks still break away
    within a millisecond (a lock-up at matched speeds from open does not ask whether the lock would
    hold, and the engine's torque steps from speed to torque control), but not most."""
    ftp = hh.load_cycle("ftp75")
    first = ftp.time_s <= 300.0
    cycles = (hh.load_cycle("eudc"), DriveCycle("ftp75_300s", ftp.time_s[first], ftp.speed_mps[first],
                                               ftp.grade_rad[first], "ftp75, first 300 s", ()))
    vehicle = hh.load_vehicle().replace(**{"clutch.conventional.max_torque_nm": torque_nm})
    for cycle in cycles:
        r = hh.simulate(cycle, vehicle, strategy="ice")
        clutch = [e for e in r.events if e.kind == "clutch"]
        held = [b.t - a.t for a, b in zip(clutch, clutch[1:]) if a.target.endswith("/locked")]
        assert r.clutch_couplings > 0 and sum(h > 1e-3 for h in held) > 0.7 * len(held), cycle.name
        assert abs(r.energy_residual_pct) < 0.1
