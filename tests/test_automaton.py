"""The automaton's structure: Table 2.3 patterns, reachability, priorities, and its documentation."""

import importlib.util
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from hybrid_hev.automaton import powertrain_location
from hybrid_hev.layout import CLUTCH_OPEN, D_GEAR, N_DISCRETE, N_MEMORY, Q_SLIP_REVERSED_AT, Q_SLIP_SIGN, S_TIME, S_W_IN
from hybrid_hev.parameters import load_vehicle, model_parameters
from hybrid_hev.supervisor import STRATEGIES, STRATEGY_MODES, build_automaton, must_decouple

ROOT = Path(__file__).resolve().parents[1]

# thesis Table 2.3: number -> (role, clutch on, throttle, EM voltage, EM, ICE)
TABLE_2_3 = {
    1: ("Standstill", False, "0", "0", 0, 0),
    2: ("Standstill charging", True, "> 0", "> 0", -1, 1),
    3: ("ICE mode", True, "> 0", "0", 0, 1),
    4: ("Electric mode", False, "0", "> 0", 1, 0),
    5: ("Hybrid mode", True, "> 0", "> 0", 1, 1),
    6: ("Charging mode", True, "> 0", "> 0", -1, 1),
    7: ("Braking mode", False, "0", "> 0", -1, 0),
    8: ("Coasting mode", False, "0", "> 0", -1, 0),
}


def test_hybrid_strategy_has_every_mode_of_table_2_3_with_its_pattern():
    modes = build_automaton("hybrid").modes_by_number
    assert sorted(modes) == list(range(1, 9))
    for number, (role, clutch_on, throttle, em_voltage, em, ice) in TABLE_2_3.items():
        m = modes[number]
        assert (m.role, m.clutch_on, m.throttle, m.em_voltage, m.em, m.ice) == (role, clutch_on, throttle,
                                                                                 em_voltage, em, ice)
        assert m.clutch_substates == ((0, 1, 2) if clutch_on else (CLUTCH_OPEN,))


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_location_is_reachable_and_has_an_exit(strategy):
    a = build_automaton(strategy)
    g = a.graph
    for component, start in a.initial.items():
        nodes = {n for n in g.nodes if n[0] == component}
        reached = nx.descendants(g, (component, start)) | {(component, start)}
        assert nodes <= reached, f"unreachable in {component}: {sorted(nodes - reached)}"
        for n in nodes:
            assert any(v != n for _, v in g.out_edges(n)), f"{n} has no exit"
    assert {a.modes[m].number for m in STRATEGY_MODES[strategy]} == set(a.modes_by_number)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_edges_leaving_a_location_have_distinct_priorities_or_distinct_guards(strategy):
    a = build_automaton(strategy)
    seen = {}
    for e in a.edges:
        key = (e.component, e.source, e.priority)
        if key in seen:
            other = seen[key]
            assert (e.guard_text(), e.when_text) != (other.guard_text(), other.when_text), \
                f"{e.source}: '{e.label}' and '{other.label}' share priority {e.priority} and guard"
        seen[key] = e


def test_strategies_keep_to_their_modes():
    ice = build_automaton("ice")
    assert set(ice.modes) == {"standstill", "ice"}
    electric = build_automaton("electric")
    assert not any(m.ice for m in electric.modes.values())
    assert powertrain_location("standstill", CLUTCH_OPEN) == build_automaton("hybrid").initial["powertrain"]


def test_rule_tables_in_docs_match_the_automaton():
    spec = importlib.util.spec_from_file_location("generate_modes", ROOT / "docs" / "generate_modes.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = (ROOT / "docs" / "modes.md").read_text(encoding="utf-8")
    documented = text.split(module.MARKER, 1)[1].strip()
    assert documented == module.generated_tables().strip(), "run: python docs/generate_modes.py"


def _random_points(strategy: str, n: int, seed: int):
    """``n`` (params, q, d, signals) points in gear, every signal drawn near the thresholds the guards
    compare it with (or anywhere in its range), so that each guard term is positive about half the time."""
    rng = np.random.default_rng(seed)
    params = model_parameters(load_vehicle(), strategy)
    a = build_automaton(strategy)
    conditions = {c for e in list(a.edges) + [d for d, _ in a.dominated] for c in e.conditions}
    for _ in range(n):
        q = rng.uniform(0.0, 2.0, N_MEMORY)
        q[Q_SLIP_SIGN] = rng.choice([-1.0, 0.0, 1.0])
        d = np.zeros(N_DISCRETE, dtype=np.int64)
        d[D_GEAR] = rng.integers(1, 6)
        sig = rng.uniform(-300.0, 300.0, 16)
        sig[S_TIME] = rng.uniform(0.0, 3.0)
        for c in sorted(conditions, key=lambda c: rng.random()):
            threshold = c.threshold(params, q, d)
            if np.isfinite(threshold) and rng.random() < 0.5:
                sig[c.signal] = threshold + rng.normal(0.0, 0.01 * max(abs(threshold), 1.0))
        yield params, q, d, sig


def _holds(conditions, params, q, d, sig) -> bool:
    return all(c.sign * (sig[c.signal] - c.threshold(params, q, d)) > 0.0 for c in conditions)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_a_left_out_edge_never_holds_without_the_edge_that_fires_first(strategy):
    """Each dominated edge is left out rightly: wherever its guard holds, the guard of the higher-priority
    edge named for it holds too (the implications between thresholds are those the validation ensures)."""
    a = build_automaton(strategy)
    kept = {id(e) for e in a.edges}
    assert all(id(first) in kept and id(dead) not in kept for dead, first in a.dominated)
    checked = 0
    for point in _random_points(strategy, 3000, seed=1):
        for dead, first in a.dominated:
            if _holds(dead.conditions, *point):
                checked += 1
                assert _holds(first.conditions, *point), (dead.name, first.name)
    assert checked > 0 or not a.dominated


def test_sticking_lock_up_is_left_out_where_the_em_takes_over_below_the_decouple_speed():
    """A slip sticks between idle and the decouple speed; in the hybrid's engine modes the EM takes over
    there, so only the conventional car keeps the sticking lock-up."""
    dead = {(d.source, d.label): f.label for d, f in build_automaton("hybrid").dominated}
    for mode in ("ice", "hybrid", "charging"):
        assert dead[(f"{mode}/slipping", "lock-up (sticking above idle)")] == "input shaft too slow for the ICE"
    ice = build_automaton("ice")
    assert not ice.dominated
    assert any(e.label == "lock-up (sticking above idle)" for e in ice.edges)


def test_above_the_decouple_speed_the_plain_lock_up_fires_where_a_slip_would_stick():
    """Limiting the sticking lock-up to the band below the decouple speed changes nothing: above it, the
    plain lock-up (same priority, listed first) holds wherever the sticking guard without that limit does."""
    ice = build_automaton("ice")
    slipping = [e for e in ice.edges if e.source == "ice/slipping"]
    plain = next(e for e in slipping if e.label == "lock-up")
    sticking = next(e for e in slipping if e.label == "lock-up (sticking above idle)")
    assert plain.priority == sticking.priority and slipping.index(plain) < slipping.index(sticking)
    assert must_decouple in sticking.conditions
    unlimited = [c for c in sticking.conditions if c is not must_decouple]
    checked = 0
    for params, q, d, sig in _random_points("ice", 3000, seed=2):
        q[Q_SLIP_REVERSED_AT] = sig[S_TIME] - 5e-4  # within the stiction window
        if _holds(unlimited, params, q, d, sig) and not _holds([must_decouple], params, q, d, sig) \
                and sig[S_W_IN] != must_decouple.threshold(params, q, d):
            checked += 1
            assert _holds(plain.conditions, params, q, d, sig)
    assert checked > 0


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_thresholds_that_do_not_say_they_read_the_event_memory_do_not(strategy):
    """The simulator resolves a threshold without ``reads_memory`` once per discrete state: its value
    must not change with q. Each one is evaluated with q zero and with q random, in every gear."""
    p = model_parameters(load_vehicle(), strategy)
    rng = np.random.default_rng(7)
    conditions = {id(c): c for e in build_automaton(strategy).edges for c in e.conditions}.values()
    for c in conditions:
        for gear in range(6):
            d = np.zeros(N_DISCRETE, dtype=np.int64)
            d[D_GEAR] = gear
            values = [c.threshold(p, q, d) for q in (np.zeros(N_MEMORY), *rng.uniform(-10, 10, (3, N_MEMORY)))]
            # those that say they read it do (the probe tells them apart)
            assert (len(set(values)) > 1) == c.reads_memory, c.text


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_a_locations_assignment_puts_its_component_there(strategy):
    """Automaton.assignment is the inverse of location_of, for every location of every component."""
    automaton = build_automaton(strategy)
    for component in ("powertrain", "gearbox", "em_sync"):
        for location in automaton.locations(component):
            d = np.zeros(N_DISCRETE, dtype=np.int64)
            for slot, value in automaton.assignment(component, location):
                d[slot] = value
            assert automaton.location_of(component, d) == location
