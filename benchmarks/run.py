"""Benchmark suite: compile and cold start, every bundled cycle on the fast and the reference path,
speed and accuracy against the tolerance, FASTSim 3 on the same cycles, scaling with the cycle
length, and throughput on 1 and 2 processes.

Usage: python benchmarks/run.py [--cycles NAME ...] [--repeats 7] [--no-reference] [--no-fastsim]
                                [--no-compile] [--no-tolerance] [--no-scaling]
                                [--output benchmarks/results.json]

Prints one table per part and writes every figure to ``--output`` (JSON). Warm figures are the
minimum and median of ``--repeats`` runs after a run that loads or compiles the code (the whole
cycles' repeats in rounds over the cases); the hybrid's lambda is calibrated once per cycle
beforehand, outside the timing. The reference path runs twice per case with the same lambda (the
faster run counts); ours are timed again right after FASTSim's on the same cycles. Speed is compared
only as ratios measured in this same process run: on a shared machine absolute times drift with the
load (reported as the load average).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import bench_memory  # the sibling script: peak memory of one case in a fresh process
import numba
import numpy as np

import hybrid_hev as hh
from hybrid_hev.export import write_text_atomic
from hybrid_hev.layout import N_DYNAMIC
from hybrid_hev.study import (
    ProcessExecutor,
    Sweep,
    cartesian_points,
    parse_axis,
    run_sweep,
)

FASTSIM_VEHICLES = {"ice": "2012_Ford_Fusion.yaml", "hybrid": "2021_Hyundai_Sonata_Hybrid_Blue_thrml.yaml"}
FASTSIM_CYCLES = ("udds", "hwfet")
SCALING_FACTORS = (1, 2, 4, 8)
THROUGHPUT_RUNS = 16         # eudc hybrid runs per worker count
THROUGHPUT_WORKERS = (1, 2)
COLD_START_ARGS = ("run", "eudc", "--lambda", "2.6", "--quiet")
TOLERANCE_CYCLES = ("ftp75", "nedc")
REFERENCE_REPEATS = 2  # runs of the reference path per case (each takes seconds)
TOLERANCES = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7)  # the last is the accuracy reference


class Timings(list):
    """Wall times [s] of repeated runs, with the process CPU time [s] of each in ``cpu`` and, for runs
    of ``simulate``, the share of each inside the compiled integrator in ``compiled``."""

    def __init__(self):
        super().__init__()
        self.cpu: list[float] = []
        self.compiled: list[float] = []


def _summary(times: Timings) -> dict:
    return {"min_s": min(times), "median_s": statistics.median(times), "repeats": len(times),
            "cpu_median_s": statistics.median(times.cpu)}


def _timed(repeats: int, function, *args, **kwargs) -> tuple[Timings, object]:
    """Wall and CPU time of ``repeats`` calls of ``function(*args, **kwargs)``; on a loaded machine the
    wall time grows, the CPU time of this single-threaded work much less."""
    times, value = Timings(), None
    for _ in range(repeats):
        value = _time_call(times, function, *args, **kwargs)
    return times, value


def _time_call(times: Timings, function, *args, **kwargs):
    """``function(*args, **kwargs)``, its wall and CPU time appended to ``times``."""
    c0, t0 = time.process_time(), time.perf_counter()
    value = function(*args, **kwargs)
    times.append(time.perf_counter() - t0)
    times.cpu.append(time.process_time() - c0)
    if isinstance(value, hh.Result):
        times.compiled.append(value.solver["integrator_s"] / value.wall_time_s)
    return value


def machine() -> dict:
    return {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(), "numpy": np.__version__, "numba": numba.__version__,
            "load_average_1min": os.getloadavg()[0]}


# --- compile and cold start ---------------------------------------------------------------------
_FIRST_RUN = """
import json, time
t0 = time.perf_counter()
import hybrid_hev as hh
t1 = time.perf_counter()
hh.simulate("eudc", strategy="ice")
t2 = time.perf_counter()
hh.simulate("eudc", strategy="ice")
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_run_s": t2 - t1, "warm_run_s": t3 - t2}))
"""


def _first_run(env: dict) -> dict:
    out = subprocess.run([sys.executable, "-P", "-c", _FIRST_RUN], env=env, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _cli() -> list[str]:
    script = Path(sys.executable).with_name("hybrid-hev")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "hybrid_hev.cli"]


def _timed_command(command: list[str], env: dict, repeats: int) -> Timings:
    """Wall time, and the CPU time of the finished child process, of ``repeats`` runs of ``command``."""
    times = Timings()
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(command, env=env, check=True)
        times.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        times.cpu.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return times


def bench_compile(repeats: int) -> dict:
    """Fresh processes: the first simulation with an empty compile cache, then with the cache it
    left, and the whole command ``hybrid-hev run eudc --lambda 2.6 --quiet`` with that cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = _first_run(env)
        cached = _first_run(env)
        command = _cli() + list(COLD_START_ARGS)
        subprocess.run(command, env=env, check=True)
        starts = _timed_command(command, env, repeats)
    return {"empty_cache": cold, "with_cache": cached,
            "compile_s": cold["first_run_s"] - cold["warm_run_s"],
            "cold_start_command": " ".join(["hybrid-hev", *COLD_START_ARGS]), "cold_start": _summary(starts)}


def print_compile(c: dict) -> None:
    print("\nCompile and cold start (fresh processes)")
    print(f"  first eudc ice run, empty cache: {c['empty_cache']['first_run_s']:.2f} s "
          f"(warm run {c['empty_cache']['warm_run_s']:.3f} s; compile about {c['compile_s']:.2f} s)")
    print(f"  first eudc ice run, with cache:  {c['with_cache']['first_run_s']:.2f} s "
          f"(import of hybrid_hev {c['with_cache']['import_s']:.2f} s)")
    s = c["cold_start"]
    print(f"  `{c['cold_start_command']}` end to end: median {s['median_s']:.2f} s, min {s['min_s']:.2f} s, "
          f"CPU median {s['cpu_median_s']:.2f} s ({s['repeats']} runs)")


# --- whole cycles -------------------------------------------------------------------------------
def _rhs_by_purpose(solver: dict) -> dict:
    """The fast path's RHS evaluations by what they were for, from its counters: two per accepted and
    per rejected step, n_dyn + 1 per Jacobian (its columns and the time derivative), one at the start
    of each integration stretch; the rest check guards inside steps and locate events."""
    parts = {"accepted_steps": 2 * solver["steps"], "rejected_steps": 2 * solver["rejected"],
             "jacobians": (N_DYNAMIC + 1) * solver["jacobians"], "stretch_starts": solver["advance_calls"]}
    parts["guards_and_event_location"] = solver["evaluations"] - sum(parts.values())
    return parts


def _cases(names):
    """(name, cycle, vehicle, strategy, lambda) for each cycle with both strategies: the bundled
    vehicle, the hybrid at its lambda calibrated at the default tolerance."""
    vehicle = hh.load_vehicle()
    for name in names:
        cycle = hh.load_cycle(name)
        for strategy in ("hybrid", "ice"):
            lam = hh.calibrate_lambda(vehicle, cycle).ecms_lambda if strategy == "hybrid" else "auto"
            yield name, cycle, vehicle, strategy, lam


def _run_row(name: str, cycle, strategy: str, times: Timings, result) -> dict:
    """The figures every timed case reports: its timings, real-time factor, steps, fuel and couplings."""
    return {"cycle": name, "strategy": strategy, **_summary(times),
            "real_time_factor": cycle.duration_s / statistics.median(times), "steps": result.solver["steps"],
            "fuel_kg": result.fuel_kg, "couplings": result.clutch_couplings}


def bench_cycles(names: list[str], repeats: int, reference: bool) -> list[dict]:
    """Every case on the fast path, its repeats in rounds of one run of each case after a first run of
    each (not timed): a spell of load on the machine then touches one repeat of many cases, not many
    repeats of one. The reference path after them, the faster of REFERENCE_REPEATS runs per case."""
    cases = list(_cases(names))
    timings = [Timings() for _ in cases]
    for name, cycle, vehicle, strategy, lam in cases:
        hh.simulate(cycle, vehicle, strategy, ecms_lambda=lam)
    for _ in range(repeats):
        results = [_time_call(times, hh.simulate, cycle, vehicle, strategy, ecms_lambda=lam)
                   for times, (name, cycle, vehicle, strategy, lam) in zip(timings, cases)]
    rows = []
    for times, result, (name, cycle, vehicle, strategy, lam) in zip(timings, results, cases):
        row = {**_run_row(name, cycle, strategy, times, result), "duration_s": cycle.duration_s,
               "rejected": result.solver["rejected"], "rhs_evaluations": result.solver["evaluations"],
               "jacobians": result.solver["jacobians"], "events": len(result.events),
               "rhs_by_purpose": _rhs_by_purpose(result.solver),
               "integrator_share": statistics.median(times.compiled)}
        if reference:  # the faster of its runs: a spell of load during one would flatter the ratio
            ref_times, ref = _timed(REFERENCE_REPEATS, hh.simulate, cycle, vehicle, strategy, ecms_lambda=lam,
                                    backend="reference")
            ref_time = min(ref_times)
            row["reference"] = {"wall_s": ref_time, "cpu_s": min(ref_times.cpu), "repeats": len(ref_times),
                                "rhs_evaluations": ref.solver["evaluations"], "fuel_kg": ref.fuel_kg,
                                "couplings": ref.clutch_couplings, "events": len(ref.events)}
            row["reference_over_fast"] = ref_time / row["median_s"]
            row["fuel_difference_pct"] = 100.0 * (result.fuel_kg - ref.fuel_kg) / ref.fuel_kg
        rows.append(row)
        _print_cycle_row(row)
    return rows


def print_breakdown(rows: list[dict]) -> None:
    print("\nWhere the fast path's time goes: share of the run inside the compiled integrator, and its RHS "
          "evaluations by purpose")
    print(f"  {'cycle':7s} {'strategy':8s} {'compiled':>8s} {'steps':>6s} {'rejected':>8s} {'Jacobians':>9s} "
          f"{'starts':>6s} {'guards/events':>13s}")
    for r in rows:
        p, total = r["rhs_by_purpose"], r["rhs_evaluations"]
        print(f"  {r['cycle']:7s} {r['strategy']:8s} {100 * r['integrator_share']:7.0f}% "
              + " ".join(f"{100 * p[k] / total:{w}.0f}%" for k, w in
                         (("accepted_steps", 5), ("rejected_steps", 7), ("jacobians", 8), ("stretch_starts", 5),
                          ("guards_and_event_location", 12))))


def print_cycle_header() -> None:
    print("\nWhole cycles, fast path warm (min and median of the repeats) and reference path (the faster of "
          f"{REFERENCE_REPEATS} runs)")
    print(f"  {'cycle':7s} {'strategy':8s} {'min s':>7s} {'med s':>7s} {'x real':>7s} {'steps':>7s} {'RHS':>8s} "
          f"{'jacs':>6s} {'events':>6s} {'ref s':>7s} {'ref/fast':>8s} {'fuel diff':>9s} {'couplings':>10s}")


def _print_cycle_row(r: dict) -> None:
    line = (f"  {r['cycle']:7s} {r['strategy']:8s} {r['min_s']:7.3f} {r['median_s']:7.3f} "
            f"{r['real_time_factor']:7.0f} {r['steps']:7d} {r['rhs_evaluations']:8d} {r['jacobians']:6d} "
            f"{r['events']:6d}")
    if "reference" in r:
        ref = r["reference"]
        line += (f" {ref['wall_s']:7.2f} {r['reference_over_fast']:8.1f} {r['fuel_difference_pct']:8.4f}% "
                 f"{r['couplings']:>4d}/{ref['couplings']:<5d}")
    print(line, flush=True)


# --- speed and accuracy against the tolerance -----------------------------------------------------
def bench_tolerance(repeats: int) -> list[dict]:
    """The fast path at each of TOLERANCES on TOLERANCE_CYCLES; results compared with the tightest. The
    hybrid's lambda is calibrated at the default tolerance and held fixed."""
    rows = []
    for name, cycle, vehicle, strategy, lam in _cases(TOLERANCE_CYCLES):
        runs = []
        for rtol in TOLERANCES:
            times, result = _timed(repeats, hh.simulate, cycle, vehicle, strategy, ecms_lambda=lam, rtol=rtol)
            runs.append((rtol, times, result))
        tightest = runs[-1][2]
        sequence = [(e.kind, e.target) for e in tightest.events]
        for rtol, times, result in runs:
            row = {**_run_row(name, cycle, strategy, times, result), "rtol": rtol,
                   "fuel_change_pct": 100.0 * (result.fuel_kg - tightest.fuel_kg) / tightest.fuel_kg,
                   "couplings_tightest": tightest.clutch_couplings,
                   "same_transitions": [(e.kind, e.target) for e in result.events] == sequence}
            rows.append(row)
            _print_tolerance_row(row)
    return rows


def print_tolerance_header() -> None:
    print(f"\nSpeed and accuracy against rtol (fast path; compared with rtol {TOLERANCES[-1]:g})")
    print(f"  {'cycle':7s} {'strategy':8s} {'rtol':>6s} {'med s':>7s} {'x real':>7s} {'steps':>7s} "
          f"{'fuel change':>11s} {'couplings':>10s} {'same transitions':>16s}")


def _print_tolerance_row(r: dict) -> None:
    print(f"  {r['cycle']:7s} {r['strategy']:8s} {r['rtol']:6.0e} {r['median_s']:7.3f} {r['real_time_factor']:7.0f} "
          f"{r['steps']:7d} {r['fuel_change_pct']:10.4f}% {r['couplings']:>4d}/{r['couplings_tightest']:<5d} "
          f"{'yes' if r['same_transitions'] else 'no':>16s}", flush=True)


# --- FASTSim 3 ----------------------------------------------------------------------------------
def _fastsim_walk(sim_drive):
    """FASTSim's whole-cycle walk of ``sim_drive``: ``run`` since FASTSim 3.1, ``walk`` before."""
    return sim_drive.run if hasattr(sim_drive, "run") else sim_drive.walk


def bench_fastsim(repeats: int) -> dict:
    """``SimDrive.run()`` (``walk()`` before FASTSim 3.1, now its deprecated alias) of FASTSim's bundled
    cars on its bundled cycles, each followed by as many runs of ours on the same cycle with the
    comparable strategy, so that both are timed in the same seconds; the ratio is of the medians."""
    try:
        import fastsim
    except ImportError:
        return {"available": False, "install": 'pip install "hybrid_hev[bench]"'}
    ours = {(name, strategy): (cycle, vehicle, lam)
            for name, cycle, vehicle, strategy, lam in _cases(FASTSIM_CYCLES)}
    rows = []
    for strategy, vehicle_file in FASTSIM_VEHICLES.items():
        vehicle = fastsim.Vehicle.from_resource(vehicle_file)
        for name in FASTSIM_CYCLES:
            cycle = fastsim.Cycle.from_resource(f"{name}.csv")
            our_cycle, our_vehicle, lam = ours[(name, strategy)]
            sd = fastsim.SimDrive(vehicle, cycle)
            _fastsim_walk(sd)()  # warm-up
            hh.simulate(our_cycle, our_vehicle, strategy, ecms_lambda=lam)
            times, our_times = Timings(), Timings()
            for _ in range(repeats):
                sd = fastsim.SimDrive(vehicle, cycle)
                _time_call(times, _fastsim_walk(sd))
            for _ in range(repeats):  # right after, not alternated: each with its own code and data cached
                _time_call(our_times, hh.simulate, our_cycle, our_vehicle, strategy, ecms_lambda=lam)
            row = {"vehicle": vehicle_file, "cycle": name, "compared_with": strategy, **_summary(times),
                   "ours": _summary(our_times)}
            row["ours_over_fastsim"] = row["ours"]["median_s"] / row["median_s"]
            row["ours_over_fastsim_cpu"] = row["ours"]["cpu_median_s"] / row["cpu_median_s"]
            rows.append(row)
    return {"available": True, "version": getattr(fastsim, "__version__", "?"), "runs": rows}


def print_fastsim(f: dict) -> None:
    print("\nFASTSim 3 SimDrive.run() (walk), same process")
    if not f["available"]:
        print(f"  fastsim is not installed; install the bench extra: {f['install']}")
        return
    print(f"  {'vehicle':44s} {'cycle':6s} {'min ms':>7s} {'med ms':>7s} {'ours ms':>7s} {'ours/FASTSim':>12s} "
          f"{'(CPU)':>6s}")
    for r in f["runs"]:
        print(f"  {r['vehicle']:44s} {r['cycle']:6s} {1e3 * r['min_s']:7.1f} {1e3 * r['median_s']:7.1f} "
              f"{1e3 * r['ours']['median_s']:7.1f} {r['ours_over_fastsim']:12.1f} {r['ours_over_fastsim_cpu']:6.1f}"
              f"  (against {r['compared_with']})")


# --- scaling and throughput ---------------------------------------------------------------------
def _memory_in_fresh_process(factor: int) -> dict:
    """bench_memory.py's measurement of one case (``factor`` x ftp75) in a fresh process."""
    out = subprocess.run([sys.executable, bench_memory.__file__, "--cycle", "ftp75", "--child", str(factor), "0.1"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def bench_scaling(repeats: int) -> list[dict]:
    """ftp75 driven 1, 2, 4 and 8 times back to back (hybrid, bench_memory's fixed lambda): warm wall
    time here, and the peak memory of the run in a fresh process (bench_memory.py)."""
    vehicle = hh.load_vehicle()
    base = hh.load_cycle("ftp75")
    rows = []
    for factor in SCALING_FACTORS:
        cycle = base.repeated(factor)
        times, result = _timed(repeats, hh.simulate, cycle, vehicle, "hybrid", ecms_lambda=bench_memory.ECMS_LAMBDA)
        memory = _memory_in_fresh_process(factor)
        rows.append({"repeats_of_ftp75": factor, "duration_s": cycle.duration_s, **_summary(times),
                     "steps": result.solver["steps"], "peak_allocated_mb": memory["peak_mb"],
                     "rss_growth_mb": memory["rss_growth_mb"]})
    return rows


def print_scaling(rows: list[dict]) -> None:
    print("\nScaling: ftp75 back to back, hybrid (memory: the run and its Result, in a fresh process)")
    print(f"  {'x ftp75':>7s} {'min s':>7s} {'med s':>7s} {'s per ftp75':>11s} {'CPU s':>7s} {'steps':>8s} "
          f"{'peak alloc MB':>13s} {'RSS growth MB':>13s}")
    for r in rows:
        print(f"  {r['repeats_of_ftp75']:7d} {r['min_s']:7.3f} {r['median_s']:7.3f} "
              f"{r['median_s'] / r['repeats_of_ftp75']:11.3f} {r['cpu_median_s']:7.2f} {r['steps']:8d} "
              f"{r['peak_allocated_mb']:13.1f} {r['rss_growth_mb']:13.1f}")


def _eudc_sweep(n: int, first_torque_nm: float) -> Sweep:
    """``n`` distinct eudc hybrid runs (clutch capacities 1 N m apart) at a fixed lambda."""
    axis = parse_axis(f"clutch.hybrid.max_torque_nm={','.join(str(first_torque_nm + k) for k in range(n))}")
    return Sweep((hh.load_cycle("eudc"),), tuple(cartesian_points([axis])), ("hybrid",),
                 ecms_lambda=bench_memory.ECMS_LAMBDA)


def bench_throughput() -> list[dict]:
    """A sweep of THROUGHPUT_RUNS eudc hybrid runs on a process pool of 1 and of 2 workers (no store),
    after a warm-up sweep that starts every worker and loads the compiled code."""
    rows = []
    for workers in THROUGHPUT_WORKERS:
        with ProcessExecutor(workers) as pool:
            run_sweep(_eudc_sweep(workers, 150.0), pool)
            t0 = time.perf_counter()
            outcome = run_sweep(_eudc_sweep(THROUGHPUT_RUNS, 160.0), pool)
            wall = time.perf_counter() - t0
        failed = [r["error"] for r in outcome.records if r["error"] is not None]
        if failed:
            raise RuntimeError(f"a sweep run failed: {failed[0]}")
        rows.append({"workers": workers, "runs": THROUGHPUT_RUNS, "wall_s": wall, "runs_per_s": THROUGHPUT_RUNS / wall})
    return rows


def print_throughput(rows: list[dict]) -> None:
    print("\nSweep throughput: eudc hybrid runs on a process pool (hybrid_hev.study)")
    for r in rows:
        print(f"  {r['workers']} process(es): {r['runs']} runs in {r['wall_s']:.2f} s, {r['runs_per_s']:.2f} runs/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", nargs="+", default=list(hh.bundled_cycles()))
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--no-reference", action="store_true")
    parser.add_argument("--no-fastsim", action="store_true")
    parser.add_argument("--no-compile", action="store_true")
    parser.add_argument("--no-tolerance", action="store_true", help="skip speed and accuracy against rtol")
    parser.add_argument("--no-scaling", action="store_true", help="skip scaling and throughput")
    parser.add_argument("--output", type=Path, default=Path(__file__).with_name("results.json"))
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, got {args.repeats}")

    results = {"machine": machine()}
    m = results["machine"]
    print(f"{m['cpus']} CPUs ({m['processor']}), Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}; "
          f"load average {m['load_average_1min']:.2f}")
    if not args.no_compile:
        results["compile"] = bench_compile(args.repeats)
        print_compile(results["compile"])
    hh.simulate("eudc", strategy="ice")  # load (or compile) the code in this process
    print_cycle_header()
    results["cycles"] = bench_cycles(args.cycles, args.repeats, not args.no_reference)
    print_breakdown(results["cycles"])
    if not args.no_tolerance:
        print_tolerance_header()
        results["tolerance"] = bench_tolerance(max(1, args.repeats // 2 + 1))
    if not args.no_fastsim:
        results["fastsim"] = bench_fastsim(args.repeats)
        print_fastsim(results["fastsim"])
    if not args.no_scaling:
        results["scaling"] = bench_scaling(max(1, args.repeats // 2))
        print_scaling(results["scaling"])
        results["throughput"] = bench_throughput()
        print_throughput(results["throughput"])
    results["machine"]["load_average_1min_at_end"] = os.getloadavg()[0]
    print(f"\nload average at the end {results['machine']['load_average_1min_at_end']:.2f}; "
          f"figures written to {args.output}")
    write_text_atomic(args.output, json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
