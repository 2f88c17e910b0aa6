"""Peak memory against cycle length: the hybrid on 1 to 10 FTP-75s back to back.

Usage: python benchmarks/bench_memory.py [--repeats 1 2 4 5 8 10] [--output-steps 0.1 1.0] [--cycle ftp75]

Each case runs in a fresh Python process, so that one run's memory does not hide another's. The
child compiles the integrator on a short run first, then measures the simulation and its Result
(trace, event log, summary): the peak of Python allocations (tracemalloc, numpy arrays included)
and the growth of the process's peak resident set (ru_maxrss) over the compiled baseline. The
hybrid runs with a fixed ECMS lambda, so that every case is one simulation.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

ECMS_LAMBDA = 2.6


def child(cycle_name: str, repeats: int, output_step_s: float) -> dict:
    import resource
    import time
    import tracemalloc

    import hybrid_hev as hh

    hh.simulate("eudc", strategy="ice")  # compile outside the measurement
    cycle = hh.load_cycle(cycle_name).repeated(repeats)
    vehicle = hh.load_vehicle()
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tracemalloc.start()
    start = time.perf_counter()
    result = hh.simulate(cycle, vehicle, strategy="hybrid", ecms_lambda=ECMS_LAMBDA, output_step_s=output_step_s)
    wall_s = time.perf_counter() - start
    _, peak = tracemalloc.get_traced_memory()
    rss_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"repeats": repeats, "output_step_s": output_step_s, "simulated_h": result.duration_s / 3600.0,
            "events": len(result.events), "trace_rows": len(result.trace), "peak_mb": peak / 1e6,
            "rss_growth_mb": (rss_after - rss_before) / 1e3, "wall_s": wall_s,
            "residual_pct": result.energy_residual_pct}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycle", default="ftp75")
    parser.add_argument("--repeats", nargs="+", type=int, default=[1, 2, 4, 5, 8, 10])
    parser.add_argument("--output-steps", nargs="+", type=float, default=[0.1, 1.0])
    parser.add_argument("--child", nargs=2, metavar=("REPEATS", "OUTPUT_STEP"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(args.cycle, int(args.child[0]), float(args.child[1]))))
        return
    print(f"{'cycle':>10s} {'output step':>11s} {'simulated':>9s} {'events':>7s} {'trace rows':>10s} "
          f"{'peak alloc':>10s} {'RSS growth':>10s} {'wall':>7s} {'residual':>9s}")
    print(f"{'':>10s} {'[s]':>11s} {'[h]':>9s} {'':>7s} {'':>10s} {'[MB]':>10s} {'[MB]':>10s} {'[s]':>7s} {'[%]':>9s}")
    for step in args.output_steps:
        for n in args.repeats:
            out = subprocess.run([sys.executable, __file__, "--cycle", args.cycle, "--child", str(n), str(step)],
                                 check=True, capture_output=True, text=True).stdout
            r = json.loads(out.strip().splitlines()[-1])
            print(f"{f'{n} x {args.cycle}':>10s} {step:>11g} {r['simulated_h']:>9.2f} {r['events']:>7d} "
                  f"{r['trace_rows']:>10d} {r['peak_mb']:>10.1f} {r['rss_growth_mb']:>10.1f} {r['wall_s']:>7.1f} "
                  f"{r['residual_pct']:>9.1e}", flush=True)


if __name__ == "__main__":
    main()
