"""The terminal report of a run (rich): header, summary, mode / clutch / gear timelines, clutch
phases, energy ledger, time in mode, transition counts per automaton edge, events.

Everything is read from the Result (its event log, trace and time shares); nothing is re-simulated.
The layout follows ``console.width`` and holds down to 60 columns. A console without a colour system
(``--plain``, ``NO_COLOR``, output not a terminal) gets the same text without escape codes: every
strip tells its states apart by glyph, colour only adds emphasis.
"""

from __future__ import annotations

from rich.console import Console
from rich.markup import escape
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from .result import LEDGER_SPENT, LEDGER_SUPPLIED, Result
from .strips import sparkline, state_strip, time_axis
from .timeline import (
    Segment,
    clutch_phases,
    clutch_segments,
    gear_segments,
    mode_segments,
    time_in,
)

__all__ = ["print_summary", "print_cycles", "timeline_lines", "MODE_GLYPHS", "CLUTCH_GLYPHS"]

LABEL_CELLS = 8  # the row labels left of the strips ("clutch  ")

MODE_GLYPHS = {"standstill": "·", "standstill_charging": ":", "ice": "I", "electric": "E", "hybrid": "H",
               "charging": "C", "braking": "B", "coasting": "~"}
MODE_STYLES = {"standstill": "grey50", "standstill_charging": "bold cyan", "ice": "bold red",
               "electric": "bold green", "hybrid": "bold yellow", "charging": "bold blue",
               "braking": "bold magenta", "coasting": "bold white"}
CLUTCH_GLYPHS = {"open": "─", "slipping": "▒", "locked": "█"}
CLUTCH_STYLES = {"open": "grey50", "slipping": "bold red", "locked": "bold cyan"}
GEAR_STYLES = {"neutral": "grey50"}


def _gear_glyph(state: str) -> str:
    return "N" if state == "neutral" else state.split()[-1]


def _legend(items: list[tuple[str, str, str]], width: int) -> list[Text]:
    """``glyph name share`` items packed into lines of at most ``width`` cells."""
    lines: list[Text] = []
    line = Text(" " * LABEL_CELLS)
    for glyph, label, style in items:
        item = Text.assemble((glyph, style), f" {label}")
        if line.cell_len > LABEL_CELLS and line.cell_len + 2 + item.cell_len > width:
            lines.append(line)
            line = Text(" " * LABEL_CELLS)
        if line.cell_len > LABEL_CELLS:
            line.append("  ")
        line.append_text(item)
    lines.append(line)
    return lines


def _row(label: str, strip: Text) -> Text:
    return Text.assemble(f"{label:<{LABEL_CELLS}}"[:LABEL_CELLS], strip)


def timeline_lines(result: Result, width: int) -> list[Text]:
    """Speed sparkline, mode, clutch and gear strips over one time axis, and their legends, for a
    console ``width`` cells wide."""
    cells = max(width - LABEL_CELLS, 10)
    trace = result.trace
    modes, clutch, gears = mode_segments(result), clutch_segments(result), gear_segments(result)
    t0, t1 = modes[0].start_s, modes[-1].end_s
    top = float(trace["speed_kmh"].max())
    marks, labels = time_axis(t0, t1, cells)
    gear_glyphs = {s.state: _gear_glyph(s.state) for s in gears}
    lines = [
        Text(f"speed 0 to {top:.0f} km/h; one cell = {(t1 - t0) / cells:.1f} s", style="bold"),
        _row("speed", sparkline(trace["t_s"], trace["speed_kmh"], cells, t0, t1, top=top, style="bold")),
        _row("mode", state_strip(modes, cells, MODE_GLYPHS, MODE_STYLES)),
        _row("clutch", state_strip(clutch, cells, CLUTCH_GLYPHS, CLUTCH_STYLES)),
        _row("gear", state_strip(gears, cells, gear_glyphs, GEAR_STYLES)),
        _row("", marks), _row("t [s]", labels),
    ]
    duration = t1 - t0

    def items(segments: list[Segment], glyphs, styles):
        return [(glyphs[s], f"{s} {100 * t / duration:.1f} %", styles.get(s, ""))
                for s, t in sorted(time_in(segments).items(), key=lambda kv: -kv[1])]

    for title, legend in (("mode", items(modes, MODE_GLYPHS, MODE_STYLES)),
                          ("clutch", items(clutch, CLUTCH_GLYPHS, CLUTCH_STYLES)),
                          ("gear", items(gears, gear_glyphs, GEAR_STYLES))):
        first, *rest = _legend(legend, width)
        lines.append(Text.assemble(f"{title:<{LABEL_CELLS}}"[:LABEL_CELLS], first[LABEL_CELLS:]))
        lines.extend(rest)
    return lines


def _header(result: Result, vehicle: str | None) -> Panel:
    lam = ""
    if result.ecms_lambda is not None:
        how = (f"calibrated in {result.lambda_calibration_runs} runs" if result.lambda_calibration_runs
               else "fixed")
        lam = f"\nECMS lambda [bold]{result.ecms_lambda:.4g}[/] ({how})"
    vehicle_line = f"vehicle [bold]{escape(vehicle)}[/]\n" if vehicle else ""
    return Panel.fit(f"{vehicle_line}cycle [bold]{escape(result.cycle)}[/] · strategy [bold]{result.strategy}[/] · "
                     f"backend {result.backend}{lam}", title="hybrid_hev run")


def _species(per_km: dict[str, float]) -> str:
    return " / ".join(f"{per_km[k]:.3f}" for k in ("co", "hc", "nox"))


def _summary(result: Result) -> Table:
    t = Table(show_header=False, box=None, pad_edge=False)
    t.add_column(style="cyan")
    t.add_column(justify="right")
    rows = [
        ("duration", f"{result.duration_s:.0f} s"), ("distance", f"{result.distance_km:.3f} km"),
        ("fuel", f"{result.fuel_l_per_100km:.2f} L/100 km ({result.fuel_kg * 1000:.1f} g)"),
        ("SOC initial / final", f"{result.soc_initial:.4f} / {result.soc_final:.4f}"),
        ("SOC min / max", f"{result.soc_min:.4f} / {result.soc_max:.4f}"),
        ("clutch couplings", f"{result.clutch_couplings}"),
        ("clutch open / slipping / locked", f"{result.clutch_open_time_pct:.1f} / {result.clutch_slip_time_pct:.2f} / "
                                            f"{result.clutch_locked_time_pct:.1f} %"),
        ("clutch dissipated energy", f"{result.clutch_dissipated_energy_j:.1f} J (slip {result.clutch_slip_energy_j:.1f}"
                                     f" + lock-up {result.clutch_lockup_loss_j:.2f})"),
        ("synchronizer losses", f"{result.synchronizer_loss_j:.1f} J"),
        ("CO / HC / NOx after catalyst", f"{_species(result.emissions_g_per_km)} g/km "
                                         f"({'cold' if result.cold_start else 'hot'} start)"),
        ("CO / HC / NOx before catalyst", f"{_species(result.emissions_before_cat_g_per_km)} g/km"),
        ("speed error RMS / max", f"{result.speed_rmse_kmh:.3f} / {result.speed_max_error_kmh:.3f} km/h"),
        ("energy ledger residual", f"{result.energy_residual_j:.1f} J ({result.energy_residual_pct:.4f} %)"),
        ("events", f"{len(result.events)}"),
        ("wall time", f"{result.wall_time_s:.3f} s ({result.duration_s / result.wall_time_s:,.0f} x real time)"),
    ]
    for k, v in rows:
        t.add_row(k, v)
    return t


def _clutch_phase_table(result: Result) -> Table:
    """Coupled and decoupled durations, the figures thesis Figures 3.11-3.12 draw as bars."""
    phases = clutch_phases(result)
    t = Table(title="clutch phases (thesis Fig. 3.11-3.12)", title_justify="left")
    t.add_column("")
    durations = {}
    for state in ("decoupled", "coupled"):
        t.add_column(state, justify="right")
        durations[state] = [p.duration_s for p in phases if p.state == state]
    t.add_row("phases", *(str(len(d)) for d in durations.values()))
    for label, stat in (("total", sum), ("mean", lambda d: sum(d) / len(d)), ("longest", max),
                        ("first", lambda d: d[0]), ("last", lambda d: d[-1])):
        t.add_row(Text(f"{label} [s]"), *(f"{stat(d):.1f}" if d or stat is sum else "" for d in durations.values()))
    return t


def _ledger_table(result: Result) -> Table:
    """The energy ledger: every item supplied and spent, in kJ and as a share of the energy supplied."""
    e = result.energy_j
    supplied = sum(abs(e[k]) for k in LEDGER_SUPPLIED)
    t = Table(title="energy ledger", title_justify="left")
    t.add_column("item", overflow="fold")
    t.add_column(Text("[kJ]"), justify="right")
    t.add_column(Text("of supplied [%]"), justify="right", overflow="fold")
    for side, keys in (("supplied", LEDGER_SUPPLIED), ("spent", LEDGER_SPENT)):
        t.add_row(Text(side, style="bold"), "", "")
        for k in keys:
            share = f"{100 * e[k] / supplied:.3f}" if supplied else ""
            t.add_row(f"  {k.replace('_', ' ')}", f"{e[k] / 1e3:.3f}", share)
    t.add_row(Text("residual", style="bold"), f"{result.energy_residual_j / 1e3:.3f}",
              f"{result.energy_residual_pct:.4f}")
    t.add_row(Text("(fuel chemical energy)"), f"{e['fuel_chemical'] / 1e3:.3f}", "")
    return t


def _mode_table(result: Result) -> Table:
    modes = Table(title="time in mode", title_justify="left")
    modes.add_column("mode")
    modes.add_column(Text("time [s]"), justify="right")
    modes.add_column(Text("share [%]"), justify="right")
    for name, seconds in sorted(result.mode_time_s.items(), key=lambda kv: -kv[1]):
        modes.add_row(name, f"{seconds:.1f}", f"{100 * seconds / result.duration_s:.1f}")
    return modes


def _edge_table(result: Result) -> Table:
    """How often each automaton edge fired, by component."""
    t = Table(title=f"transitions per edge ({sum(result.edge_counts.values())})", title_justify="left")
    t.add_column("component", overflow="fold")
    t.add_column("edge", overflow="fold")
    t.add_column("count", justify="right")
    for name, n in sorted(result.edge_counts.items(), key=lambda kv: (-kv[1], kv[0])):
        component, edge = name.split(": ", 1)
        t.add_row(component, Text(edge), str(n))
    return t


def _event_table(result: Result, events_shown: int | None) -> Table:
    shown = list(result.events) if events_shown is None else list(result.events)[:events_shown]
    ev = Table(title=f"events ({len(shown)} of {len(result.events)})", title_justify="left")
    for col in ("t [s]", "kind", "from -> to", "edge"):
        ev.add_column(Text(col), justify="right" if col == "t [s]" else "left", overflow="fold")
    for e in shown:
        ev.add_row(f"{e.t:.3f}", e.kind, Text(f"{e.source} -> {e.target}" if e.source else ""), Text(e.label))
    return ev


def print_summary(result: Result, console: Console | None = None, events_shown: int | None = 12,
                  vehicle: str | None = None) -> None:
    """The whole report of ``result``: ``events_shown`` events (``None``: all), ``vehicle`` named in
    the header when given."""
    c = console or Console()
    c.print(_header(result, vehicle))
    c.print(_summary(result))
    c.print()
    c.print(Text("timeline", style="bold underline"))
    for line in timeline_lines(result, c.width):
        c.print(line, no_wrap=True, overflow="crop", crop=True)
    c.print()
    c.print(_clutch_phase_table(result))
    c.print(_ledger_table(result))
    c.print(_mode_table(result))
    if result.edge_counts:
        c.print(_edge_table(result))
    c.print(_event_table(result, events_shown))


def print_cycles(cycles, console: Console | None = None) -> None:
    """Table of drive cycles: duration, distance, top speed, source."""
    c = console or Console()
    t = Table(title="bundled drive cycles", title_justify="left")
    for col, just in (("name", "left"), ("duration [s]", "right"), ("distance [km]", "right"),
                      ("max speed [km/h]", "right"), ("description", "left")):
        t.add_column(Text(col), justify=just)
    for cyc in cycles:
        desc = next((h.split(":", 1)[1].strip() for h in cyc.header if h.lower().startswith("description")), "")
        t.add_row(cyc.name, f"{cyc.duration_s:.0f}", f"{cyc.distance_km:.3f}", f"{cyc.max_speed_kmh:.1f}", desc)
    c.print(t)
