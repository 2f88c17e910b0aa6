"""ICE against hybrid on the same cycles, in the layout of the thesis's chapter 3 tables."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources

from rich.console import Console
from rich.table import Table

from .result import Result

__all__ = ["Comparison", "compare", "thesis_results", "print_comparison"]

STRATEGY_PAIR = ("hybrid", "ice")


def thesis_results() -> dict:
    """{cycle: {strategy: {metric: value}}} of thesis chapter 3 (EUDC and FTP-75)."""
    text = resources.files("hybrid_hev.data").joinpath("thesis_results.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


@dataclass
class Comparison:
    """Results by cycle and strategy, with the thesis's figures where it has them."""

    results: dict[str, dict[str, Result]]

    def metrics(self, cycle: str, strategy: str) -> dict[str, float]:
        r = self.results[cycle][strategy]
        return {"clutch_closed_pct": r.clutch_slip_time_pct + r.clutch_locked_time_pct,
                "clutch_couplings": r.clutch_couplings, "clutch_dissipated_energy_j": r.clutch_dissipated_energy_j,
                "fuel_l_per_100km": r.fuel_l_per_100km, "calculation_time_s": r.wall_time_s,
                "duration_s": r.duration_s, "soc_drift": r.soc_final - r.soc_initial,
                **{f"{k}_g_per_km": v for k, v in r.emissions_g_per_km.items()},
                **{f"{k}_before_cat_g_per_km": v for k, v in r.emissions_before_cat_g_per_km.items()}}

    def to_dict(self) -> dict:
        reference = thesis_results()
        return {cycle: {s: {"ours": self.metrics(cycle, s), "thesis": reference.get(cycle, {}).get(s),
                            "result": self.results[cycle][s].to_dict()} for s in STRATEGY_PAIR}
                for cycle in self.results}


def compare(cycles, vehicle=None, **simulate_options) -> Comparison:
    """Run the ICE car and the hybrid (calibrated lambda) on each cycle."""
    import hybrid_hev as hh

    results = {}
    for cycle in cycles:
        c = cycle if isinstance(cycle, hh.DriveCycle) else hh.load_cycle(cycle)
        results[c.name] = {s: hh.simulate(c, vehicle, strategy=s, **simulate_options) for s in STRATEGY_PAIR}
    return Comparison(results)


_TABLES = (
    ("Table 3.1 clutch closed [% of cycle]", "clutch_closed_pct", "{:.2f}"),
    ("Table 3.2 clutch couplings", "clutch_couplings", "{:d}"),
    ("Table 3.3 clutch dissipated energy [J]", "clutch_dissipated_energy_j", "{:.1f}"),
    ("Table 3.4 fuel consumption [L/100 km]", "fuel_l_per_100km", "{:.2f}"),
    ("Table 3.7 calculation time [s]", "calculation_time_s", "{:.3f}"),
)
_EMISSION_TABLES = {"eudc": "Table 3.5 emissions of EUDC [g/km]", "ftp75": "Table 3.6 emissions of FTP75 [g/km]"}
_SPECIES = (("CO", "co"), ("HC", "hc"), ("NOx", "nox"))


def print_comparison(comparison: Comparison, console: Console | None = None) -> None:
    """One table per thesis table: rows are cycles, columns ours and the thesis's for each strategy."""
    c = console or Console()
    reference = thesis_results()
    for title, key, fmt in _TABLES:
        t = Table(title=title, title_justify="left")
        t.add_column("cycle")
        for s in STRATEGY_PAIR:
            t.add_column(f"{s}", justify="right")
            t.add_column(f"{s} (thesis)", justify="right", style="dim")
        for cycle in comparison.results:
            row = [cycle]
            for s in STRATEGY_PAIR:
                value = comparison.metrics(cycle, s)[key]
                row.append(fmt.format(int(value) if fmt == "{:d}" else value))
                ref = reference.get(cycle, {}).get(s, {}).get(key)
                row.append("" if ref is None else fmt.format(int(ref) if fmt == "{:d}" else ref))
            t.add_row(*row)
        c.print(t)
    for cycle in comparison.results:
        t = Table(title=_EMISSION_TABLES.get(cycle, f"emissions of {cycle} [g/km]"), title_justify="left")
        t.add_column("species")
        for s in STRATEGY_PAIR:
            t.add_column(f"{s}", justify="right")
            t.add_column(f"{s} (thesis)", justify="right", style="dim")
            t.add_column(f"{s} before catalyst", justify="right")
        for label, key in _SPECIES:
            row = [label]
            for s in STRATEGY_PAIR:
                m = comparison.metrics(cycle, s)
                ref = reference.get(cycle, {}).get(s, {}).get(f"{key}_g_per_km")
                row += [f"{m[f'{key}_g_per_km']:.3f}", "" if ref is None else f"{ref:.2f}",
                        f"{m[f'{key}_before_cat_g_per_km']:.3f}"]
            t.add_row(*row)
        c.print(t)
    notes = Table(title="charge sustenance and cycle", title_justify="left")
    for col in ("cycle", "duration [s]", "hybrid lambda", "hybrid SOC drift", "fuel saving [%]"):
        notes.add_column(col, justify="right")
    for cycle, pair in comparison.results.items():
        saving = 100.0 * (1.0 - pair["hybrid"].fuel_l_per_100km / pair["ice"].fuel_l_per_100km)
        notes.add_row(cycle, f"{pair['ice'].duration_s:.0f}", f"{pair['hybrid'].ecms_lambda:.4f}",
                      f"{pair['hybrid'].soc_final - pair['hybrid'].soc_initial:+.4f}", f"{saving:.1f}")
    c.print(notes)
