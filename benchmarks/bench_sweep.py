"""Sweep throughput: runs per minute of an EUDC hybrid sweep on 1 and 2 worker processes.

Usage: python benchmarks/bench_sweep.py [--runs 12] [--workers 1 2] [--lambda auto|VALUE]

Each run is a distinct clutch size (clutch.hybrid.max_torque_nm), so no run reuses another's lambda
calibration. For each pool size, a warm-up sweep first starts the workers and compiles the
integrator in each (reported as start-up); the timed sweep then runs on the warm pool. No store is
used, so every run is computed. The load average is printed, since the figures depend on it.
"""

from __future__ import annotations

import argparse
import os
import time

import hybrid_hev as hh
from hybrid_hev.calibration import lambda_option
from hybrid_hev.study import ProcessExecutor, SerialExecutor, Sweep, cartesian_points, parse_axis, run_sweep


def _sweep(cycle, lo: float, n: int, ecms_lambda) -> Sweep:
    values = ",".join(f"{lo + 5.0 * i:g}" for i in range(n))
    return Sweep((cycle,), tuple(cartesian_points([parse_axis(f"clutch.hybrid.max_torque_nm={values}")])),
                 ("hybrid",), ecms_lambda=ecms_lambda)


def _timed(sweep, executor) -> tuple[float, object]:
    t0 = time.perf_counter()
    outcome = run_sweep(sweep, executor)
    return time.perf_counter() - t0, outcome


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=12)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--lambda", dest="ecms_lambda", default="auto")
    args = parser.parse_args()
    ecms_lambda = lambda_option(args.ecms_lambda)
    cycle = hh.load_cycle("eudc")
    print(f"eudc hybrid, lambda {ecms_lambda}, {args.runs} runs per timed sweep, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'executor':12s} {'start-up [s]':>12s} {'sweep [s]':>10s} {'runs/min':>9s} {'speed-up':>9s} "
          f"{'failed':>7s} {'load avg':>9s}")
    timed = _sweep(cycle, 150.0, args.runs, ecms_lambda)
    first, _ = _timed(_sweep(cycle, 100.0, 1, ecms_lambda), SerialExecutor())   # compiles in this process
    elapsed, outcome = _timed(timed, SerialExecutor())
    base = args.runs / elapsed * 60.0
    print(f"{'serial':12s} {first:12.1f} {elapsed:10.1f} {base:9.1f} {'-':>9s} {outcome.failed:7d} "
          f"{os.getloadavg()[0]:9.2f}")
    rates = {}
    for workers in args.workers:
        with ProcessExecutor(workers) as pool:
            startup, _ = _timed(_sweep(cycle, 100.0, 2 * workers, ecms_lambda), pool)
            elapsed, outcome = _timed(timed, pool)
        rates[workers] = args.runs / elapsed * 60.0
        speedup = rates[workers] / rates[min(rates)] if min(rates) != workers else 1.0
        print(f"{f'{workers} process' + ('es' if workers > 1 else ''):12s} {startup:12.1f} {elapsed:10.1f} "
              f"{rates[workers]:9.1f} {speedup:9.2f} {outcome.failed:7d} {os.getloadavg()[0]:9.2f}")


if __name__ == "__main__":
    main()
