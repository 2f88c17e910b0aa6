"""Cost of the progress hook: whole-cycle runs without a hook, with a no-op hook and with the progress
bar drawing to an in-memory terminal.

Usage: python benchmarks/bench_progress.py [--cycle ftp75] [--strategy ice] [--repeats 7]

The three variants run interleaved, after a warm-up run that compiles; the figures are medians of
``--repeats`` runs of ``Simulation.run`` (no calibration), and the ratios are measured in this process.
"""

from __future__ import annotations

import argparse
import io
import statistics
import time

from rich.console import Console

import hybrid_hev as hh
from hybrid_hev.progress import RunProgress
from hybrid_hev.simulate import Simulation


def _run(cycle, vehicle, strategy, make_hook) -> tuple[float, int]:
    with make_hook() as hook:
        t0 = time.perf_counter()
        sim = Simulation(cycle, vehicle, strategy, on_progress=hook).run()
        return time.perf_counter() - t0, sim.stats["advance_calls"]


class _NoHook:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return None


class _NoOp(_NoHook):
    def __enter__(self):
        return lambda sim: None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycle", default="ftp75")
    parser.add_argument("--strategy", default="ice")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    cycle, vehicle = hh.load_cycle(args.cycle), hh.load_vehicle()
    Simulation(cycle, vehicle, args.strategy).run()  # compile
    variants = {"no hook": _NoHook, "no-op hook": _NoOp,
                "progress bar": lambda: RunProgress(Console(file=io.StringIO(), force_terminal=True), delay_s=0.0)}
    times: dict[str, list[float]] = {name: [] for name in variants}
    calls = 0
    for _ in range(args.repeats):
        for name, make in variants.items():
            dt, calls = _run(cycle, vehicle, args.strategy, make)
            times[name].append(dt)
    base = statistics.median(times["no hook"])
    print(f"{args.cycle} {args.strategy}: {calls} hook calls per run, medians of {args.repeats} runs")
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"  {name:13s} {med:7.3f} s  ratio to no hook {med / base:6.3f}")


if __name__ == "__main__":
    main()
