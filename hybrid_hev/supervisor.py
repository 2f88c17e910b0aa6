"""Assembles the automaton of a strategy from the mode modules and the clutch, gearbox and
synchronizer edges (thesis 2.2, 2.6.1.1, 2.6.2, Tables 2.3 and 2.5).

Clutch in the clutch-on modes (AMT behaviour, documented in docs/modes.md):
- ``open`` there means *engagement pending*: during a shift, or while the engine matches speeds;
- engaging with |slip| <= lock_slip locks at once (momentum-conserving reset, loss logged);
  otherwise the clutch slips (launch, or after the synchronization timeout);
- slipping locks when the slip reverses and the torque needed to stay locked is a hysteresis below
  T_fmax (and, in gear, the input shaft turns above the decouple speed), else the slip reverses; a slip
  that reverses again within the stiction window is sticking and locks between idle and the decouple
  speed; a locked clutch breaks away when that torque exceeds T_fmax, and slips when the input shaft
  falls below idle under traction (the engine is held above idle: hysteresis between idle and the
  decouple speed);
- every shift opens the clutch and re-engages it after the synchronizer has engaged the new gear.
"""

from __future__ import annotations

import math
from functools import lru_cache

from . import resets
from .modes import load_modes
from .automaton import Automaton, Condition, Edge, Mode, dominated_edges, gearbox_location, powertrain_location
from .conditions import can_couple, must_decouple, no_traction, traction
from .layout import (CLUTCH_LOCKED, CLUTCH_OPEN, CLUTCH_SLIPPING, D_GEAR, D_HELD, D_MODE,
                     D_SHIFT_TARGET, MODE_STANDSTILL, MODE_STANDSTILL_CHARGING, Q_PENDING_SINCE, Q_SHIFT_END,
                     Q_SLIP_REVERSED_AT, Q_SLIP_SIGN,
                     S_ABS_SLIP, S_LOCK_MARGIN, S_SLIP_DIRECTED, S_SPEED, S_TIME, S_W_IN, S_W_IN_WHEELS)

STRATEGY_MODES = {
    "hybrid": ("standstill", "standstill_charging", "ice", "electric", "hybrid", "charging", "braking", "coasting"),
    "ice": ("standstill", "ice"),
    "electric": ("standstill", "electric", "braking", "coasting"),
}
STRATEGIES = tuple(STRATEGY_MODES)

_STANDSTILL_MODES = (MODE_STANDSTILL, MODE_STANDSTILL_CHARGING)
SLIP_DEADBAND_RAD_S = 0.01  # above the speed resolution of the integrator at default tolerances (~1e-3)
# a slip that reverses again this soon after a reversal is sticking: friction drives it back towards
# zero from both sides (driveline-driven reversals lie a part of a shuffle period, >= 0.1 s, apart)
STICTION_WINDOW_S = 1e-3

matched = Condition(S_ABS_SLIP, "<", lambda p, q, d: p.clutch_actuation_lock_slip_rad_s, "lock_slip")
unmatched = Condition(S_ABS_SLIP, ">", lambda p, q, d: p.clutch_actuation_lock_slip_rad_s, "lock_slip")
below_couple_speed = Condition(S_W_IN, "<", can_couple.threshold, "couple_speed")
# validated: decouple_speed >= idle_speed, so an input shaft below idle is below the decouple speed too
below_idle = Condition(S_W_IN, "<", lambda p, q, d: p.engine_idle_speed_rad_s, "idle_speed", (must_decouple,))
above_idle = Condition(S_W_IN, ">", lambda p, q, d: p.engine_idle_speed_rad_s, "idle_speed")


def _decouple_speed_if_in_gear(p, q, d) -> float:
    return p.supervisor_decouple_speed_rad_s if d[D_GEAR] > 0 else -math.inf


lock_speed_if_in_gear = Condition(S_W_IN, ">", _decouple_speed_if_in_gear, "decouple_speed (in gear)")
fast_enough_if_in_gear = Condition(
    S_W_IN, ">", lambda p, q, d: p.supervisor_couple_speed_rad_s if d[D_GEAR] > 0 else -math.inf,
    "couple_speed (in gear)")
# an open clutch locks in gear only where the wheels hold the input shaft above the decouple speed: the
# shaft itself rings after every step of the clutch torque, by more than the band from the decouple to the
# couple speed after an anti-stall release, and a lock-up at a swing's crest would last until it swings back
wheels_hold_speed_if_in_gear = Condition(S_W_IN_WHEELS, ">", _decouple_speed_if_in_gear, "decouple_speed (in gear)")
leaves_lock_band = Condition(
    S_ABS_SLIP, ">", lambda p, q, d: p.clutch_actuation_lock_slip_rad_s if q[Q_SLIP_SIGN] == 0.0 else math.inf,
    "lock_slip (crossing not armed)", reads_memory=True)
sync_timed_out = Condition(S_TIME, ">", lambda p, q, d: q[Q_PENDING_SINCE] + p.clutch_actuation_sync_timeout_s,
                           "engagement pending + sync_timeout", reads_memory=True)
# a deadband keeps integration error near zero slip from reading as a reversal
slip_reversed = Condition(S_SLIP_DIRECTED, "<", lambda p, q, d: -SLIP_DEADBAND_RAD_S, "-slip deadband")
# a slipping clutch locks only with the torque to stay locked a hysteresis below T_fmax; a locked one
# breaks away above T_fmax (lock_exceeded): ringing of the driveline near the limit cannot lock and
# break the clutch away at every crossing of the slip
def _lock_hysteresis_nm(p, q, d) -> float:
    return p.clutch_actuation_lock_hysteresis * p.clutch_max_torque_nm


lock_holds = Condition(S_LOCK_MARGIN, ">", _lock_hysteresis_nm, "lock_hysteresis x T_fmax")
lock_short = Condition(S_LOCK_MARGIN, "<", _lock_hysteresis_nm, "lock_hysteresis x T_fmax")
reversed_just_now = Condition(S_TIME, "<", lambda p, q, d: q[Q_SLIP_REVERSED_AT] + STICTION_WINDOW_S,
                              "last slip reversal + stiction window", reads_memory=True)
lock_exceeded = Condition(S_LOCK_MARGIN, "<", lambda p, q, d: 0.0, "0")
shift_done = Condition(S_TIME, ">", lambda p, q, d: q[Q_SHIFT_END], "shift end", reads_memory=True)


def _shifting(d) -> bool:
    return d[D_SHIFT_TARGET] > 0


def _settled(d) -> bool:
    return d[D_SHIFT_TARGET] == 0


def _in_gear(d) -> bool:
    return d[D_GEAR] > 0


def _settled_in_gear(d) -> bool:
    return d[D_SHIFT_TARGET] == 0 and d[D_GEAR] > 0


def _clutch_edges(mode: Mode) -> list[Edge]:
    """The clutch substate edges of a clutch-on mode.

    A standstill mode holds the car in neutral, so its input shaft is at rest while the clutch is open:
    the engine (at idle or above) cannot match its speed, only slip it up, and no edge needs a gear.
    """
    loc = lambda c: powertrain_location(mode.name, c)  # noqa: E731
    o, s, k = loc(CLUTCH_OPEN), loc(CLUTCH_SLIPPING), loc(CLUTCH_LOCKED)
    e = lambda *a, **kw: Edge("powertrain", *a, **kw)  # noqa: E731
    edges = [
        e(o, s, "engage by slipping (sync timeout)", 102, (sync_timed_out, unmatched, fast_enough_if_in_gear),
          resets.begin_slip, _settled, "no shift in progress"),
        e(s, k, "lock-up", 101, (slip_reversed, lock_holds, lock_speed_if_in_gear), resets.lock_clutch),
        e(s, s, "slip reversal (torque above T_fmax)", 102, (slip_reversed, lock_short), resets.reverse_slip),
        e(k, s, "break-away", 101, (lock_exceeded,), resets.break_away),
    ]
    if mode.number in _STANDSTILL_MODES:
        return edges
    return edges + [
        e(o, k, "lock-up at matched speeds", 100, (matched, fast_enough_if_in_gear, wheels_hold_speed_if_in_gear),
          resets.lock_clutch, _settled, "no shift in progress"),
        e(o, k, "lock-up as speeds cross", 100, (slip_reversed, fast_enough_if_in_gear, wheels_hold_speed_if_in_gear),
          resets.lock_clutch, _settled, "no shift in progress"),
        e(o, o, "arm speed matching", 105, (leaves_lock_band,), resets.arm_speed_matching),
        e(o, s, "engage by slipping (launch)", 101, (traction, below_couple_speed),
          resets.begin_slip, _settled_in_gear, "in gear"),
        e(s, o, "release for shift", 100, (), None, _shifting, "shift in progress"),
        e(s, s, "slip reversal (engine held above idle)", 104, (slip_reversed, must_decouple),
          resets.reverse_slip, _in_gear, "in gear"),
        # above the decouple speed the plain lock-up fires first (same priority, listed first): the sticking
        # lock-up is the band between idle and the decouple speed, where only the conventional car slips
        e(s, k, "lock-up (sticking above idle)", 101,
          (slip_reversed, reversed_just_now, lock_holds, above_idle, must_decouple), resets.lock_clutch, _in_gear,
          "in gear"),
        e(s, o, "release (anti-stall)", 103, (no_traction, must_decouple), resets.await_engagement,
          _in_gear, "in gear"),
        e(k, o, "release for shift", 100, (), resets.await_engagement, _shifting, "shift in progress"),
        e(k, s, "slip to keep the engine above idle", 102, (traction, below_idle), resets.begin_slip,
          _in_gear, "in gear"),
        e(k, o, "release (anti-stall)", 103, (no_traction, must_decouple), resets.await_engagement,
          _in_gear, "in gear"),
    ]


def _gearbox_edges() -> list[Edge]:
    edges = []
    e = lambda *a, **kw: Edge("gearbox", *a, **kw)  # noqa: E731
    driving = lambda d: d[D_MODE] not in _STANDSTILL_MODES  # noqa: E731
    for g in range(1, 6):
        edges.append(e("neutral", gearbox_location(g), f"shift into gear {g} completes", 10, (shift_done,),
                       resets.complete_shift, lambda d, g=g: d[D_SHIFT_TARGET] == g, f"synchronizing gear {g}"))
    edges.append(e("neutral", "gear 1", "select gear 1 to drive off", 20, (), resets.engage_gear,
                   lambda d: d[D_SHIFT_TARGET] == 0 and driving(d), "no shift in progress, driving mode"))
    edges.append(e("gear 1", "neutral", "neutral at standstill", 5, (), resets.neutral_at_standstill,
                   lambda d: bool(d[D_HELD]),
                   "car held"))
    for g in range(1, 5):
        up = Condition(S_SPEED, ">", lambda p, q, d, g=g: p.gearbox_upshift_mps[g], f"upshift[{g + 1}]")
        edges.append(e(gearbox_location(g), "neutral", f"up-shift {g}->{g + 1}", 10, (up,), resets.begin_shift(g, g + 1),
                       driving, "driving mode"))
    for g in range(2, 6):
        down = Condition(S_SPEED, "<", lambda p, q, d, g=g: p.gearbox_downshift_mps[g - 1], f"downshift[{g}]")
        edges.append(e(gearbox_location(g), "neutral", f"down-shift {g}->{g - 1}", 11, (down,),
                       resets.begin_shift(g, g - 1)))
    return edges


def _em_sync_edges(modes_by_number) -> list[Edge]:
    needs_em = lambda d: modes_by_number[int(d[D_MODE])].em != 0  # noqa: E731
    return [
        Edge("em_sync", "open", "engaged", "EM synchronizer engages", 10, (), resets.engage_em, needs_em, "mode uses the EM"),
        Edge("em_sync", "engaged", "open", "EM synchronizer opens", 10, (), None, lambda d: not needs_em(d),
             "mode leaves the EM off"),
    ]


def _mode_entry(strategy: str, source: Mode, target: Mode):
    """Reset of a mode change: clutch, engine and brake hold follow the target's pattern."""
    engine_on = bool(target.ice) or (strategy == "ice" and target.number == MODE_STANDSTILL)

    def reset(sim) -> None:
        resets.apply_engine_pattern(sim, engine_on)
        if target.clutch_on and not source.clutch_on:
            resets.await_engagement(sim)
        standstill_target = target.number in _STANDSTILL_MODES
        if standstill_target and not sim.d[D_HELD]:
            resets.hold_car(sim)
        elif not standstill_target and sim.d[D_HELD]:
            resets.release_car(sim)

    reset.__name__ = f"enter_{target.name}"
    return reset


def _mode_edges(strategy: str, modes: dict[str, Mode], rules: dict[str, tuple]) -> list[Edge]:
    edges = []
    for name, mode in modes.items():
        for rule in rules[name]:
            if strategy not in rule.strategies or rule.target not in modes:
                continue
            target = modes[rule.target]
            for c in rule.clutch_substates or mode.clutch_substates:
                c_to = c if (mode.clutch_on and target.clutch_on) else CLUTCH_OPEN
                edges.append(Edge("powertrain", powertrain_location(name, c), powertrain_location(target.name, c_to),
                                  rule.label, rule.priority, rule.conditions, _mode_entry(strategy, mode, target)))
    return edges


@lru_cache(maxsize=None)
def build_automaton(strategy: str) -> Automaton:
    """The automaton for ``hybrid``, ``ice`` or ``electric``."""
    if strategy not in STRATEGY_MODES:
        raise ValueError(f"unknown strategy '{strategy}'; choose one of {', '.join(STRATEGIES)}")
    modules = load_modes()
    names = STRATEGY_MODES[strategy]
    modes = {n: modules[n].MODE for n in names}
    rules = {n: modules[n].RULES for n in names}
    edges = _mode_edges(strategy, modes, rules)
    for mode in modes.values():
        if mode.clutch_on:
            edges += _clutch_edges(mode)
    edges += _gearbox_edges()
    dominated = tuple(dominated_edges(edges))  # never fire: a higher-priority edge always fires first
    dead = {id(e) for e, _ in dominated}
    edges = [e for e in edges if id(e) not in dead]
    initial = {"powertrain": powertrain_location("standstill", CLUTCH_OPEN), "gearbox": "neutral"}
    if any(m.em for m in modes.values()):  # a car whose modes never use the EM has no synchronizer 1
        edges += _em_sync_edges({m.number: m for m in modes.values()})
        initial["em_sync"] = "open"
    return Automaton(strategy, modes, edges, initial, dominated)
