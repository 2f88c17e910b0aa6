"""Figures of a run, equivalent to thesis Figures 3.1-3.14, plus the mode timeline (matplotlib).

Every figure takes one or more panels ``(title, Result)``: one for ``run``, the hybrid (a) and the
ICE car (b) for ``compare``, as the thesis pairs them. matplotlib is the optional ``plot`` extra and is
imported only here, when a figure is made; figures are drawn on matplotlib's Agg canvas (no display).
"""

from __future__ import annotations

from pathlib import Path

from .export import write_atomic
from .result import Result
from .timeline import clutch_phases, clutch_segments, mode_segments

__all__ = ["MissingExtraError", "require_matplotlib", "FIGURES", "figure", "write_figures"]

INSTALL_HINT = 'pip install "hybrid_hev[plot]"'

Panels = list[tuple[str, Result]]


class MissingExtraError(ImportError):
    """An optional dependency is not installed; the message says how to install it."""


def require_matplotlib() -> None:
    """Raise MissingExtraError unless matplotlib can be imported."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise MissingExtraError(f"plots need matplotlib; install it with: {INSTALL_HINT}") from None


def _trace_lines(panels: Panels, title: str, columns: list[tuple[str, str]], ylabel: str):
    """One axes per panel with the trace ``columns`` [(column, legend label)] against time."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 2.6 * len(panels)), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    for ax, (name, r) in zip(axes, panels):
        for column, label in columns:
            ax.plot(r.trace["t_s"], r.trace[column], lw=0.8, label=label)
        ax.set_title(name, loc="left", fontsize="medium")
        ax.set_ylabel(ylabel)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
        if len(columns) > 1:
            ax.legend(loc="upper right", fontsize="small")
    fig.suptitle(title)
    return fig


def speed(panels: Panels):
    """Reference and actual speed."""
    return _trace_lines(panels, f"Speed, {panels[0][1].cycle}",
                        [("ref_speed_kmh", "reference"), ("speed_kmh", "actual")], "speed [km/h]")


def soc(panels: Panels):
    """State of charge (thesis Figures 3.1-3.2)."""
    return _trace_lines(panels, f"State of charge, {panels[0][1].cycle}", [("soc", "SOC")], "SOC [-]")


def torque(panels: Panels):
    """Engine and EM torque (thesis Figures 3.3-3.4)."""
    return _trace_lines(panels, f"ICE and EM torque, {panels[0][1].cycle}",
                        [("t_ice_nm", "ICE"), ("t_em_nm", "EM")], "torque [N m]")


def propeller_shaft(panels: Panels):
    """Speed difference between gearbox output and propeller-shaft end (thesis Figures 3.5-3.6)."""
    return _trace_lines(panels, f"Gearbox - propeller shaft speed difference, {panels[0][1].cycle}",
                        [("prop_shaft_speed_diff_rad_s", "w_t - i_f w_f")], "speed difference [rad/s]")


def drive_shaft(panels: Panels):
    """Speed difference between propeller shaft (final drive) and wheels (thesis Figures 3.7-3.8)."""
    return _trace_lines(panels, f"Propeller shaft - drive shaft speed difference, {panels[0][1].cycle}",
                        [("drive_shaft_speed_diff_rad_s", "w_f - w_w")], "speed difference [rad/s]")


def clutch_power(panels: Panels):
    """Power dissipated by the slipping clutch (thesis Figures 3.13-3.14)."""
    return _trace_lines(panels, f"Clutch dissipated power, {panels[0][1].cycle}",
                        [("p_slip_w", "|T_cl dw|")], "dissipated power [W]")


def _segment_axes(panels: Panels, title: str):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 2.4 * len(panels)), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    fig.suptitle(title)
    return fig, axes


def clutch_state(panels: Panels):
    """Clutch open, slipping or locked over the cycle (thesis Figures 3.9-3.10)."""
    names = ("open", "slipping", "locked")
    fig, axes = _segment_axes(panels, f"Clutch state, {panels[0][1].cycle}")
    for ax, (name, r) in zip(axes, panels):
        segments = clutch_segments(r)
        times = [s.start_s for s in segments] + [segments[-1].end_s]
        levels = [names.index(s.state) for s in segments]
        ax.stairs(levels, times, baseline=None, lw=0.8)
        ax.set_yticks(range(len(names)), names)
        ax.set_ylim(-0.3, len(names) - 0.7)
        ax.set_title(name, loc="left", fontsize="medium")
        ax.set_ylabel("clutch state [-]")
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    return fig


def clutch_durations(panels: Panels):
    """Durations of the decoupled and coupled phases in sequence (thesis Figures 3.11-3.12)."""
    fig, axes = _segment_axes(panels, f"Clutch decoupled and coupled durations, {panels[0][1].cycle}")
    colours = {"decoupled": "tab:blue", "coupled": "tab:orange"}
    for ax, (name, r) in zip(axes, panels):
        phases = clutch_phases(r)
        for state, colour in colours.items():
            index = [k + 1 for k, p in enumerate(phases) if p.state == state]
            ax.bar(index, [phases[k - 1].duration_s for k in index], color=colour, width=0.8, label=state)
        ax.set_title(name, loc="left", fontsize="medium")
        ax.set_ylabel("duration [s]")
        ax.set_xlabel("phase in sequence [-]")
        ax.legend(loc="upper right", fontsize="small")
        ax.grid(alpha=0.3, axis="y")
    return fig


def mode_timeline(panels: Panels):
    """The powertrain mode over the cycle, one row per mode (Table 2.3 order)."""
    fig, axes = _segment_axes(panels, f"Powertrain mode, {panels[0][1].cycle}")
    for ax, (name, r) in zip(axes, panels):
        order = [m for _, m in sorted(r.trace.mode_names.items())]
        segments = mode_segments(r)
        present = [m for m in order if any(s.state == m for s in segments)]
        for row, mode in enumerate(present):
            bars = [(s.start_s, s.duration_s) for s in segments if s.state == mode]
            ax.broken_barh(bars, (row - 0.4, 0.8), color=f"C{order.index(mode)}")
        ax.set_yticks(range(len(present)), present)
        ax.set_ylim(-0.6, len(present) - 0.4)
        ax.set_title(name, loc="left", fontsize="medium")
        ax.set_ylabel("mode [-]")
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3, axis="x")
    return fig


FIGURES = {"speed": speed, "soc": soc, "torque": torque, "propeller_shaft": propeller_shaft,
           "drive_shaft": drive_shaft, "clutch_state": clutch_state, "clutch_durations": clutch_durations,
           "clutch_power": clutch_power, "mode_timeline": mode_timeline}


def figure(name: str, panels: Panels):
    """The matplotlib Figure ``name`` (a key of FIGURES) of ``panels``."""
    require_matplotlib()
    return FIGURES[name](panels)


def write_figures(panels: Panels, directory: str | Path, prefix: str = "", dpi: int = 100,
                  names=tuple(FIGURES)) -> list[Path]:
    """Write ``names`` figures of ``panels`` as ``directory/<prefix><name>.png``, each atomically."""
    require_matplotlib()
    out = Path(directory)
    out.mkdir(exist_ok=True)
    written = []
    for name in names:
        fig = FIGURES[name](panels)
        path = out / f"{prefix}{name}.png"
        write_atomic(path, lambda tmp, fig=fig: fig.savefig(tmp, format="png", dpi=dpi), suffix=".png")
        written.append(path)
    return written
