"""Where the steps go: the fast path's steps, rejections and evaluations by automaton location.

Usage: python benchmarks/bench_locations.py [--cycle ftp75] [--strategy hybrid] [--lambda 2.6] [--top 12]

Counts the solver statistics of every integration stretch (through ``simulate``'s ``on_progress``,
called after each stretch) against the powertrain location and gear it ran in, and prints them by
location, largest step count first. The location of a stretch is the state after it with the
transition that ended it undone.
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import hybrid_hev as hh
from hybrid_hev.layout import D_GEAR

COUNTERS = ("steps", "rejected", "evaluations")


class LocationCounter:
    """An ``on_progress`` callback adding each stretch's time and solver counters to its location."""

    def __init__(self):
        self.totals: dict[tuple[str, str], dict[str, float]] = defaultdict(lambda: defaultdict(float))
        self._sim = None

    def __call__(self, sim) -> None:
        if sim is not self._sim:  # a new simulation: count it alone
            self.totals.clear()
            self._sim, self._t, self._logged = sim, float(sim.cycle.time_s[0]), 0
            self._counts = dict.fromkeys(COUNTERS, 0)
        gear = int(sim.d[D_GEAR])
        where = (sim.automaton.location_of("powertrain", sim.d), f"gear {gear}" if gear else "neutral")
        for e in reversed(sim.log[self._logged:]):  # undo the transition that ended the stretch
            if e.t == sim.t and e.t > self._t:
                where = _before(where, e)
        row = self.totals[where]
        row["time_s"] += sim.t - self._t
        for k in COUNTERS:
            row[k] += sim.stats[k] - self._counts[k]
        self._counts = {k: sim.stats[k] for k in COUNTERS}
        self._t, self._logged = sim.t, len(sim.log)


def _before(where: tuple[str, str], event) -> tuple[str, str]:
    """(powertrain location, gear) before ``event``."""
    if event.kind in ("mode", "clutch"):
        return event.source, where[1]
    if event.kind == "gear":
        return where[0], event.source
    return where


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycle", default="ftp75")
    parser.add_argument("--strategy", default="hybrid", choices=("hybrid", "ice"))
    parser.add_argument("--lambda", dest="ecms_lambda", type=float, default=2.6, help="ECMS lambda (hybrid)")
    parser.add_argument("--top", type=int, default=12, help="locations to print")
    args = parser.parse_args()
    counter = LocationCounter()
    lam = {"ecms_lambda": args.ecms_lambda} if args.strategy == "hybrid" else {}
    result = hh.simulate(args.cycle, strategy=args.strategy, on_progress=counter, **lam)
    steps = result.solver["steps"]
    print(f"{args.cycle} {args.strategy}: {steps} steps, {result.solver['rejected']} rejected, "
          f"{steps / result.duration_s:.1f} per simulated second")
    print(f"  {'location':30s} {'gear':8s} {'time s':>7s} {'steps':>7s} {'share':>6s} {'per s':>6s} "
          f"{'rejected':>8s} {'evals/step':>10s}")
    rows = sorted(counter.totals.items(), key=lambda kv: -kv[1]["steps"])
    for (location, gear), r in rows[:args.top]:
        per_s = r["steps"] / r["time_s"] if r["time_s"] > 0 else float("nan")
        print(f"  {location:30s} {gear:8s} {r['time_s']:7.1f} {r['steps']:7.0f} {r['steps'] / steps:6.1%} "
              f"{per_s:6.1f} {r['rejected']:8.0f} {r['evaluations'] / max(r['steps'], 1):10.2f}")


if __name__ == "__main__":
    main()
