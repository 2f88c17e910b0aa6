"""Numerical health: results that do not depend on the integrator or its tolerance.

The full table for every bundled cycle (both paths, rtol 1e-4 to 1e-7) is docs/validation.md, made
by docs/generate_validation.py; the reference path on every cycle would take minutes, so the suite
checks EUDC here and in test_simulation.py (fast against reference: fuel, couplings, event sequence).
"""

import pytest

import hybrid_hev as hh
from hybrid_hev.drive_cycle import DriveCycle

FUEL_RTOL_LIMIT = 0.05e-2   # relative fuel change from rtol 1e-4 to 1e-7 (issue 8)
COASTING_LAMBDA = 2.4       # HWFET leaves coasting into hybrid at 139.8 s with this lambda


@pytest.mark.parametrize("strategy", ["hybrid", "ice"])
def test_fuel_is_stable_from_rtol_1e_4_to_1e_7_on_eudc(strategy):
    loose, tight = (hh.simulate("eudc", strategy=strategy, ecms_lambda="vehicle", rtol=rtol) for rtol in (1e-4, 1e-7))
    assert loose.fuel_kg == pytest.approx(tight.fuel_kg, rel=FUEL_RTOL_LIMIT)
    assert [(e.kind, e.source, e.target) for e in loose.events if e.kind == "mode"] == \
           [(e.kind, e.source, e.target) for e in tight.events if e.kind == "mode"]


def _modes(result):
    return [(e.source, e.target, e.label) for e in result.events if e.kind == "mode"]


def test_reference_path_fires_by_priority_when_guards_cross_together():
    """Regression: at t = 139.8 s of HWFET (lambda 2.4) the accelerator is pressed in coasting with SOC below the
    band, so 'accelerator' (to electric, priority 33) and 'accelerator, SOC below soc_high' (to hybrid,
    32) cross at the same instant through the same demand term. The reference path chose by priority
    only among guards whose located roots were bit-equal, which solve_ivp's root finder does not give
    two different guard functions: it fired 'accelerator' and then 'SOC below soc_high' at the same
    instant. Now it fires the highest-priority guard positive just past the root, as the compiled path
    does."""
    hwfet = hh.load_cycle("hwfet")
    first = hwfet.time_s <= 145.0
    cycle = DriveCycle("hwfet_145s", hwfet.time_s[first], hwfet.speed_mps[first], hwfet.grade_rad[first],
                       "bundled:hwfet, first 145 s", ())
    vehicle = hh.load_vehicle().replace(**{"supervisor.ecms_lambda": COASTING_LAMBDA})
    fast, ref = (hh.simulate(cycle, vehicle, ecms_lambda="vehicle", backend=b) for b in ("fast", "reference"))
    both = [_modes(fast), _modes(ref)]
    for modes in both:
        assert ("coasting/open", "hybrid/open", "accelerator, SOC below soc_high") in modes
    assert both[0] == both[1]
