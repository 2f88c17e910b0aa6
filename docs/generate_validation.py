"""Regenerate docs/validation.md, the numerical validation of every bundled cycle:
python docs/generate_validation.py [--output docs/validation.md]

Three tables: the energy ledger residual of every cycle x strategy, the fast path against the scipy
reference path, and the fuel under tightened tolerances. The hybrid runs with the lambda calibrated
on the fast path at the default tolerance, held fixed in the other runs so that only the integrator
or its tolerance changes. Takes about ten minutes on two cores (the reference path is the slow part).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import hybrid_hev as hh
from hybrid_hev.export import write_text_atomic

DRIVING = ("hybrid", "ice")
ELECTRIC_SOC = (0.5, 0.9)          # the bundled initial SOC, then a nearly full battery
RTOLS = (1e-4, 1e-5, 1e-6, 1e-7)
RESIDUAL_LIMIT_PCT = 0.1
FUEL_PATHS_LIMIT_PCT = 0.1
FUEL_RTOL_LIMIT_PCT = 0.05


def _supplied_j(r: hh.Result) -> float:
    e = r.energy_j
    return abs(e["engine_work"]) + abs(e["battery_electrochemical"]) + abs(e["starter"])


def _locations(r: hh.Result, kinds=("mode", "clutch")) -> list[tuple[str, str, str]]:
    return [(e.kind, e.source, e.target) for e in r.events if e.kind in kinds]


def _ledger_row(cycle: str, strategy: str, r: hh.Result, note: str = "") -> str:
    return (f"| {cycle} | {strategy}{note} | {_supplied_j(r) / 1e6:.3f} | {r.energy_residual_j:+.1f} "
            f"| {r.energy_residual_pct:+.2e} | {'yes' if abs(r.energy_residual_pct) < RESIDUAL_LIMIT_PCT else 'NO'} |")


def ledger_table(lambdas: dict[str, float]) -> list[str]:
    vehicle = hh.load_vehicle()
    lines = ["| cycle | strategy | energy supplied [MJ] | residual [J] | residual [% of supplied] | < 0.1 % |",
             "| --- | --- | --- | --- | --- | --- |"]
    for cycle in hh.bundled_cycles():
        for strategy in DRIVING:
            r = hh.simulate(cycle, vehicle, strategy=strategy)
            if strategy == "hybrid":
                lambdas[cycle] = r.ecms_lambda
            lines.append(_ledger_row(cycle, f"{strategy}" + (f" (λ = {r.ecms_lambda:.3f})" if r.ecms_lambda else ""),
                                     r))
        for soc in ELECTRIC_SOC:
            try:
                r = hh.simulate(cycle, vehicle.replace(**{"battery.initial_soc": soc}), strategy="electric")
            except hh.SimulationError as err:
                lines.append(f"| {cycle} | electric from SOC {soc} | not drivable electrically: {err} | | | |")
                continue
            lines.append(_ledger_row(cycle, f"electric from SOC {soc}", r))
            break
    return lines


def paths_table(lambdas: dict[str, float]) -> list[str]:
    lines = [("| cycle | strategy | fuel fast [g] | fuel reference [g] | difference [%] | couplings fast / reference "
              "| mode sequence identical | clutch sequence identical | events fast / reference | wall time ratio |"),
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for cycle in hh.bundled_cycles():
        for strategy in DRIVING:
            lam = lambdas[cycle] if strategy == "hybrid" else "auto"
            fast = hh.simulate(cycle, strategy=strategy, ecms_lambda=lam)
            ref = hh.simulate(cycle, strategy=strategy, ecms_lambda=lam, backend="reference")
            diff = 100.0 * (ref.fuel_kg - fast.fuel_kg) / fast.fuel_kg
            same_modes = _locations(fast, ("mode",)) == _locations(ref, ("mode",))
            same_clutch = _locations(fast) == _locations(ref)
            ok = abs(diff) < FUEL_PATHS_LIMIT_PCT and fast.clutch_couplings == ref.clutch_couplings and same_modes
            lines.append(f"| {cycle} | {strategy} | {1e3 * fast.fuel_kg:.2f} | {1e3 * ref.fuel_kg:.2f} "
                         f"| {diff:+.4f}{'' if ok else ' (FAILS)'} | {fast.clutch_couplings} / {ref.clutch_couplings} "
                         f"| {'yes' if same_modes else 'no'} | {'yes' if same_clutch else 'no'} "
                         f"| {len(fast.events)} / {len(ref.events)} | {ref.wall_time_s / fast.wall_time_s:.0f} |")
    return lines


def tolerance_table(lambdas: dict[str, float]) -> list[str]:
    lines = ["| cycle | strategy | " + " | ".join(f"fuel at rtol {r:g} [g]" for r in RTOLS)
             + " | largest change from rtol 1e-7 [%] | couplings |",
             "| --- | --- | " + " | ".join("---" for _ in RTOLS) + " | --- | --- |"]
    for cycle in hh.bundled_cycles():
        for strategy in DRIVING:
            lam = lambdas[cycle] if strategy == "hybrid" else "auto"
            runs = [hh.simulate(cycle, strategy=strategy, ecms_lambda=lam, rtol=rtol) for rtol in RTOLS]
            tight = runs[-1].fuel_kg
            change = max(abs(r.fuel_kg - tight) / tight * 100.0 for r in runs)
            couplings = sorted({r.clutch_couplings for r in runs})
            lines.append(f"| {cycle} | {strategy} | " + " | ".join(f"{1e3 * r.fuel_kg:.3f}" for r in runs)
                         + f" | {change:.4f}{'' if change < FUEL_RTOL_LIMIT_PCT else ' (FAILS)'} "
                         f"| {', '.join(map(str, couplings))} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default=str(Path(__file__).with_name("validation.md")))
    args = parser.parse_args()
    lambdas: dict[str, float] = {}
    ledger = ledger_table(lambdas)
    paths = paths_table(lambdas)
    tolerances = tolerance_table(lambdas)
    text = "\n".join([
        "# Numerical validation of the bundled cycles",
        "",
        "<!-- generated by docs/generate_validation.py; do not edit by hand -->",
        "",
        "Every bundled cycle with the bundled vehicle and default options. The hybrid's ECMS λ is calibrated",
        "for charge sustenance on the fast path at the default tolerance and held fixed in the runs of the",
        "second and third table, so that only the integrator or its tolerance changes.",
        "",
        "## Energy ledger",
        "",
        "Energy supplied (engine brake work, battery electrochemical energy, starter work) against every",
        "loss and the change of stored kinetic, spring and magnetic energy (`Result.energy_j`, see",
        "`docs/model.md`). The residual is supplied minus spent, in percent of the energy supplied",
        f"(`Result.energy_residual_pct`); the limit is {RESIDUAL_LIMIT_PCT} %. The electric strategy runs",
        f"from the bundled SOC {ELECTRIC_SOC[0]} and, when the battery runs flat, again from SOC {ELECTRIC_SOC[1]}.",
        "",
        *ledger,
        "",
        "## Fast path against the reference path",
        "",
        "The compiled Rosenbrock–W path (`backend=\"fast\"`) against scipy's LSODA (`backend=\"reference\"`),",
        f"both at the default rtol. Limits: fuel within {FUEL_PATHS_LIMIT_PCT} %, the same number of couplings",
        "and the same sequence of mode transitions. The clutch sequence compares every mode and clutch",
        "transition (source and target locations). The wall time ratio is reference over fast, measured in",
        "the same process on a loaded machine.",
        "",
        *paths,
        "",
        "## Tolerance stability",
        "",
        f"Fuel on the fast path as rtol tightens from {RTOLS[0]:g} to {RTOLS[-1]:g}; the limit on the largest",
        f"change from the tightest run is {FUEL_RTOL_LIMIT_PCT} %. The last column lists the coupling counts",
        "the four runs give.",
        "",
        *tolerances,
        "",
    ])
    write_text_atomic(args.output, text)
    print(text)


if __name__ == "__main__":
    main()
