"""DirectCall: after the first call it runs the machine code chosen for that call's argument types."""

import numba as nb
import numpy as np

import hybrid_hev as hh
from hybrid_hev.integrate.direct_call import DirectCall


def _fresh_dispatcher():
    @nb.njit
    def halve_into(x, out):
        out[0] = x / 2
        return out[0]

    return halve_into


def test_the_entry_point_is_the_one_for_the_first_calls_types_among_several():
    halve_into = _fresh_dispatcher()
    halve_into(3, np.zeros(1, dtype=np.int64))      # an integer version: 3 / 2 stored as 1
    halve_into(3.0, np.zeros(1))                    # a float version
    call = DirectCall(halve_into)
    out = np.zeros(1)
    assert call(5.0, out) == 2.5
    assert call._call is not halve_into             # the dispatcher is no longer in the way ...
    assert call(7.0, out) == 3.5 and out[0] == 3.5  # ... and the float version runs, not the integer one


def test_the_first_call_compiles_when_no_version_exists_yet():
    halve_into = _fresh_dispatcher()
    call = DirectCall(halve_into)
    assert call(1.0, np.zeros(1)) == 0.5
    assert call(9.0, np.zeros(1)) == 4.5
    assert len(halve_into.overloads) == 1


def test_a_run_gives_the_same_result_through_direct_calls_as_through_the_dispatchers(monkeypatch):
    cycle = hh.load_cycle("eudc")
    direct = hh.simulate(cycle, strategy="ice")
    monkeypatch.setattr(DirectCall, "__call__", lambda self, *args: self._dispatcher(*args))
    dispatched = hh.simulate(cycle, strategy="ice")
    assert direct.fuel_kg == dispatched.fuel_kg
    assert [(e.t, e.label) for e in direct.events] == [(e.t, e.label) for e in dispatched.events]


def test_a_discrete_state_of_another_integer_type_or_layout_is_evaluated_as_the_run_s_own():
    cycle = hh.load_cycle("eudc")
    sim = hh.Simulation(cycle, hh.load_vehicle(), "ice")
    sim.run()
    own = sim.outputs().copy()
    as_int32 = sim.outputs(sim.d.astype(np.int32))
    strided = sim.outputs(np.repeat(sim.d, 2)[::2])
    assert np.array_equal(own, as_int32) and np.array_equal(own, strided)


def test_arguments_of_another_kind_than_the_first_calls_go_through_the_dispatcher():
    halve_into = _fresh_dispatcher()
    call = DirectCall(halve_into)
    assert call(5.0, np.zeros(1)) == 2.5
    out = np.zeros(1, dtype=np.int64)
    assert call(5, out) == 2 and out[0] == 2  # the integer version, compiled now, not the float one
    strided = np.zeros(4)[::2]
    assert call(3.0, strided) == 1.5 and strided[0] == 1.5
