"""Print the tables of docs/studies.md (Markdown): clutch couplings and dissipated energy against the
clutch's maximum torque and against the supervisor's SOC thresholds, on EUDC and FTP-75, hybrid
against the ICE car. Runs on all cores; with --store, a rerun reuses finished runs.

python docs/generate_studies.py [--workers N] [--store FILE.jsonl]
"""

import argparse
import sys
import time

import hybrid_hev as hh
from hybrid_hev.study import ProcessExecutor, RunStore, Sweep, cartesian_points, parse_axis, run_sweep

CYCLES = ("eudc", "ftp75")
TORQUES = "60,80,100,130,160,200,300,500"          # N m; the thesis: 200 (HEV) and 500 (conventional)
SOC_LOW = "supervisor.soc_low=0.3,0.35,0.4,0.45"   # thesis: 0.3
SOC_HIGH = "supervisor.soc_high=0.47,0.5,0.55,0.6"  # thesis: 0.5
CLUTCH = {"hybrid": "clutch.hybrid.max_torque_nm", "ice": "clutch.conventional.max_torque_nm"}


def _fmt(value, spec):
    return "–" if value is None else format(value, spec)


def _downsizing_table(outcomes, cycle):
    print(f"\n**{cycle}**: clutch maximum torque swept; λ calibrated per run (hybrid).\n")
    print("| T_max [N m] | strategy | couplings | slip [s] | dissipated [J] | J per coupling | peak slip [rad/s] "
          "| fuel [L/100 km] | λ |")
    print("| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for strategy, outcome in outcomes.items():
        for r in outcome.records:
            if r["inputs"]["cycle"] != cycle:
                continue
            torque = r["inputs"]["parameters"][CLUTCH[strategy]]
            if r["error"]:
                print(f"| {torque:g} | {strategy} | failed: {r['error'].split(';')[0]} | | | | | | |")
                continue
            m = r["metrics"]
            print(f"| {torque:g} | {strategy} | {m['clutch_couplings']} | {m['clutch_slip_time_s']:.1f} "
                  f"| {m['clutch_dissipated_energy_j']:.0f} | {_fmt(m['energy_per_coupling_j'], '.0f')} "
                  f"| {m['peak_slip_speed_rad_s']:.0f} | {m['fuel_l_per_100km']:.2f} "
                  f"| {_fmt(m['ecms_lambda'], '.3f')} |")


def _soc_pivot(outcome, cycle, metric, spec, title):
    records = [r for r in outcome.records if r["inputs"]["cycle"] == cycle]
    highs = sorted({r["inputs"]["parameters"]["supervisor.soc_high"] for r in records})
    print(f"\n**{cycle}**, hybrid: {title}\n")
    print("| soc_low \\ soc_high | " + " | ".join(f"{h:g}" for h in highs) + " |")
    print("| ---: |" + " ---: |" * len(highs))
    for low in sorted({r["inputs"]["parameters"]["supervisor.soc_low"] for r in records}):
        cells = []
        for high in highs:
            r = next(r for r in records if r["inputs"]["parameters"] == {"supervisor.soc_low": low,
                                                                         "supervisor.soc_high": high})
            cells.append("failed" if r["error"] else _fmt(r["metrics"][metric], spec))
        print(f"| {low:g} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--store", default=None)
    args = parser.parse_args()
    cycles = tuple(hh.load_cycle(c) for c in CYCLES)
    sweeps = {f"downsizing {s}": Sweep(cycles, tuple(cartesian_points([parse_axis(f"{CLUTCH[s]}={TORQUES}")])), (s,))
              for s in ("hybrid", "ice")}
    # the thresholds at the lambda that sustains charge with the thesis's thresholds, one per cycle
    lambdas = {c.name: hh.calibrate_lambda(hh.load_vehicle(), c).ecms_lambda for c in cycles}
    soc_points = tuple(cartesian_points([parse_axis(SOC_LOW), parse_axis(SOC_HIGH)]))
    for c in cycles:
        sweeps[f"soc thresholds {c.name}"] = Sweep((c,), soc_points, ("hybrid",), ecms_lambda=lambdas[c.name])
    store = RunStore(args.store) if args.store else None
    outcomes = {}
    t0 = time.perf_counter()
    with ProcessExecutor(args.workers) as pool:
        for name, sweep in sweeps.items():
            outcomes[name] = run_sweep(sweep, pool, store)
    elapsed = time.perf_counter() - t0
    runs = sum(len(o.records) for o in outcomes.values())
    computed = sum(o.computed for o in outcomes.values())
    print(f"{runs} runs ({computed} computed) on {pool.workers} worker processes in {elapsed:.0f} s", file=sys.stderr)
    print("## Results\n\n### Downsizing: clutch maximum torque")
    downsizing = {"hybrid": outcomes["downsizing hybrid"], "ice": outcomes["downsizing ice"]}
    for cycle in CYCLES:
        _downsizing_table(downsizing, cycle)
    print("\n### SOC thresholds")
    for cycle in CYCLES:
        soc = outcomes[f"soc thresholds {cycle}"]
        print(f"\nλ fixed at {lambdas[cycle]:.4f}, the value that sustains charge on {cycle} with the thesis's "
              "thresholds (0.3, 0.5).")
        _soc_pivot(soc, cycle, "clutch_couplings", "d", "clutch couplings")
        _soc_pivot(soc, cycle, "clutch_dissipated_energy_j", ".0f", "clutch dissipated energy [J]")
        _soc_pivot(soc, cycle, "fuel_l_per_100km", ".2f", "fuel [L/100 km]")
        _soc_pivot(soc, cycle, "soc_drift", "+.3f", "SOC drift")
    if store is not None:
        store.close()


if __name__ == "__main__":
    main()
