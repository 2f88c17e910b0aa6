"""A sweep's results for people and programs: rich tables, a pivot table when two parameters vary,
CSV and JSON text."""

from __future__ import annotations

import csv
import io
import json

from rich import box
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from .metrics import METRICS
from .sweep import SweepOutcome

__all__ = ["DEFAULT_PIVOTS", "print_sweep", "pivot_table", "records_table", "sweep_csv", "sweep_json"]

DEFAULT_PIVOTS = ("clutch_couplings", "clutch_dissipated_energy_j")

_SHOWN = {  # metric: (column title, format) of the terminal table; the CSV and JSON hold every metric
    "clutch_couplings": ("couplings", "{:d}"),
    "clutch_slip_time_s": ("slip [s]", "{:.1f}"),
    "clutch_dissipated_energy_j": ("dissipated [J]", "{:.0f}"),
    "energy_per_coupling_j": ("J per coupling", "{:.0f}"),
    "peak_slip_speed_rad_s": ("peak slip rad/s", "{:.0f}"),
    "fuel_l_per_100km": ("fuel L/100km", "{:.2f}"),
    "ecms_lambda": ("lambda", "{:.3f}"),
}


def _labels(paths: list[str]) -> dict[str, str]:
    """Column labels of parameters: the key alone, unless two parameters share it."""
    keys = [p.rsplit(".", 1)[-1] for p in paths]
    return {p: k if keys.count(k) == 1 else p for p, k in zip(paths, keys)}


def _cell(value, fmt: str) -> str:
    return "-" if value is None else fmt.format(value)


def _cases(outcome: SweepOutcome) -> list[tuple[str, str]]:
    return list(dict.fromkeys((r["inputs"]["cycle"], r["inputs"]["strategy"]) for r in outcome.records))


def records_table(outcome: SweepOutcome, cycle: str, strategy: str) -> Table:
    """One row per run of ``cycle`` and ``strategy``: the varying parameters, the clutch metrics or the error."""
    records = [r for r in outcome.records if (r["inputs"]["cycle"], r["inputs"]["strategy"]) == (cycle, strategy)]
    shown = {k: v for k, v in _SHOWN.items() if k != "ecms_lambda" or strategy == "hybrid"}
    t = Table(title=f"{cycle} · {strategy}", title_justify="left", box=box.SIMPLE_HEAD, pad_edge=False)
    labels = _labels(outcome.parameters)
    for path in outcome.parameters:
        t.add_column(labels[path], justify="right")
    for title, _ in shown.values():
        t.add_column(title, justify="right")
    for r in records:
        row = [f"{r['inputs']['parameters'][p]:g}" for p in outcome.parameters]
        if r["error"] is None:
            row += [_cell(r["metrics"][k], fmt) for k, (_, fmt) in shown.items()]
        else:
            row += [f"[red]{escape(r['error'])}[/]"] + [""] * (len(shown) - 1)
        t.add_row(*row)
    return t


def pivot_table(outcome: SweepOutcome, metric: str, cycle: str, strategy: str) -> Table:
    """``metric`` over the two varying parameters (rows: the first, columns: the second)."""
    rows_path, cols_path = outcome.parameters
    cells: dict[tuple[float, float], str] = {}
    for r in outcome.records:
        if (r["inputs"]["cycle"], r["inputs"]["strategy"]) != (cycle, strategy):
            continue
        p = r["inputs"]["parameters"]
        fmt = _SHOWN.get(metric, ("", "{:.4g}"))[1]
        cells[p[rows_path], p[cols_path]] = "error" if r["error"] else _cell(r["metrics"][metric], fmt)
    row_values = sorted({a for a, _ in cells})
    col_values = sorted({b for _, b in cells})
    unit = METRICS[metric][0]
    t = Table(title=f"{metric} [{unit}] · {cycle} · {strategy}", title_justify="left")
    t.add_column(f"{rows_path} \\ {cols_path}")
    for b in col_values:
        t.add_column(f"{b:g}", justify="right")
    for a in row_values:
        t.add_row(f"{a:g}", *(cells.get((a, b), "") for b in col_values))
    return t


def print_sweep(outcome: SweepOutcome, console: Console | None = None,
                pivots: tuple[str, ...] = DEFAULT_PIVOTS) -> None:
    """The run table, then, when exactly two parameters vary, a pivot table of each of ``pivots``
    for every cycle and strategy."""
    c = console or Console()
    c.print(f"sweep: {len(outcome.records)} runs ({outcome.computed} computed, {outcome.reused} reused, "
            f"{outcome.failed} failed) on {outcome.executor}")
    for cycle, strategy in _cases(outcome):
        c.print(records_table(outcome, cycle, strategy))
    if len(outcome.parameters) != 2:
        return
    for metric in pivots:
        for cycle, strategy in _cases(outcome):
            c.print(pivot_table(outcome, metric, cycle, strategy))


def sweep_csv(outcome: SweepOutcome) -> str:
    """One row per run: key, inputs, every parameter of any point, every metric, wall time, error."""
    paths = list(dict.fromkeys(p for r in outcome.records for p in r["inputs"]["parameters"]))
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["key", "cycle", "strategy", "ecms_lambda_option", *paths, *METRICS, "wall_time_s", "error"])
    for r in outcome.records:
        inputs, metrics = r["inputs"], r["metrics"] or {}
        w.writerow([r["key"], inputs["cycle"], inputs["strategy"], inputs["ecms_lambda"],
                    *(inputs["parameters"].get(p, "") for p in paths),
                    *("" if metrics.get(k) is None else repr(metrics[k]) for k in METRICS),
                    f"{r['wall_time_s']:.6f}", r["error"] or ""])
    return out.getvalue()


def sweep_json(outcome: SweepOutcome) -> str:
    return json.dumps(outcome.to_dict(), indent=2) + "\n"
