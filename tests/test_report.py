"""The terminal report: timelines from the event log, strips whose cells follow the time shares, the
layout at any width down to 60 columns, plain output without escape codes."""

import io
import re

import numpy as np
import pytest
from rich.console import Console

import hybrid_hev as hh
from hybrid_hev.cli import main
from hybrid_hev.report import (
    CLUTCH_GLYPHS,
    LABEL_CELLS,
    MODE_GLYPHS,
    print_summary,
    timeline_lines,
)
from hybrid_hev.strips import SPARK_LEVELS, sparkline, state_cells, time_axis
from hybrid_hev.timeline import (
    Segment,
    clutch_phases,
    clutch_segments,
    gear_segments,
    mode_segments,
    time_in,
)

ESCAPE = re.compile(r"\x1b\[")
WIDTHS = (60, 73, 100, 160)


@pytest.fixture(scope="module")
def results():
    """EUDC, hybrid with a fixed lambda (no calibration) and the conventional car."""
    return {"hybrid": hh.simulate("eudc", ecms_lambda=2.6), "ice": hh.simulate("eudc", strategy="ice")}


def render(result, width, events_shown=12):
    console = Console(width=width, color_system=None, record=True, file=io.StringIO())
    print_summary(result, console, events_shown=events_shown, vehicle="bundled:default_vehicle.toml")
    return console.export_text()


# --- timelines are the result's time shares --------------------------------------------------------

@pytest.mark.parametrize("strategy", ["hybrid", "ice"])
def test_timelines_hold_the_time_shares_of_the_result(results, strategy):
    r = results[strategy]
    assert time_in(mode_segments(r)) == pytest.approx(r.mode_time_s, abs=1e-9)
    gears = {("0" if k == "neutral" else k.split()[1]): v for k, v in time_in(gear_segments(r)).items()}
    assert gears == pytest.approx(r.gear_time_s, abs=1e-9)
    clutch = time_in(clutch_segments(r))
    for state, pct in (("open", r.clutch_open_time_pct), ("slipping", r.clutch_slip_time_pct),
                       ("locked", r.clutch_locked_time_pct)):
        assert 100 * clutch.get(state, 0.0) / r.duration_s == pytest.approx(pct, abs=1e-9)


@pytest.mark.parametrize("strategy", ["hybrid", "ice"])
def test_segments_tile_the_cycle(results, strategy):
    r = results[strategy]
    for segments in (mode_segments(r), clutch_segments(r), gear_segments(r), clutch_phases(r)):
        assert segments[0].start_s == r.trace["t_s"][0] and segments[-1].end_s == r.trace["t_s"][-1]
        assert all(a.end_s == b.start_s and a.state != b.state for a, b in zip(segments, segments[1:]))


@pytest.mark.parametrize("strategy", ["hybrid", "ice"])
def test_clutch_phases_alternate_and_every_lockup_falls_in_a_coupled_one(results, strategy):
    r = results[strategy]
    phases = clutch_phases(r)
    assert phases[0].state == "decoupled"  # the car starts with the clutch open
    coupled = [p for p in phases if p.state == "coupled"]
    for c in r.couplings:
        assert any(p.start_s <= c.lock_time_s <= p.end_s for p in coupled)
    closed = sum(p.duration_s for p in coupled)
    assert 100 * closed / r.duration_s == pytest.approx(r.clutch_slip_time_pct + r.clutch_locked_time_pct)


# --- strips ----------------------------------------------------------------------------------------

def test_cells_follow_time_where_majority_would_hide_a_state():
    """A 4 s / 6 s alternation in 10 s cells: a majority vote would draw only B."""
    segments = []
    for k in range(10):
        segments += [Segment(10.0 * k, 10.0 * k + 4.0, "A"), Segment(10.0 * k + 4.0, 10.0 * k + 10.0, "B")]
    cells = state_cells(segments, 10)
    assert cells.count("A") == 4 and cells.count("B") == 6


def test_cells_of_aligned_segments_are_exact():
    cells = state_cells([Segment(0.0, 10.0, "A"), Segment(10.0, 30.0, "B"), Segment(30.0, 60.0, "C")], 6)
    assert cells == ["A", "B", "B", "C", "C", "C"]


def test_sparkline_of_a_ramp_rises_to_the_top_level():
    t = np.linspace(0.0, 100.0, 1001)
    line = sparkline(t, t, 8, 0.0, 100.0).plain
    levels = [SPARK_LEVELS.index(ch) for ch in line]
    assert len(line) == 8 and levels == sorted(levels) and line[-1] == SPARK_LEVELS[-1] and line[0] == SPARK_LEVELS[0]


def test_time_axis_labels_sit_under_their_ticks():
    marks, labels = time_axis(0.0, 1000.0, 50)
    assert len(marks.plain) == len(labels.plain) == 50
    ticks = [i for i, ch in enumerate(marks.plain) if ch != " "]
    assert ticks[0] == 0 and len(ticks) >= 3
    for match in re.finditer(r"\d+", labels.plain):
        seconds = int(match.group())
        assert seconds % 100 == 0
        pos = min(int(seconds / 1000.0 * 50), 49)  # the end of the cycle is in the last cell
        assert pos in ticks and match.start() <= pos < match.end() + 1


# --- the report ------------------------------------------------------------------------------------

def _strip(text, label):
    """The cells of the strip row ``label`` in a rendered report."""
    rows = [line for line in text.splitlines() if line.startswith(f"{label:<{LABEL_CELLS}}")]
    return rows[0][LABEL_CELLS:]


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("strategy", ["hybrid", "ice"])
def test_timeline_spans_the_width_and_the_clutch_strip_keeps_the_shares(results, strategy, width):
    r = results[strategy]
    text = render(r, width)
    cells = width - LABEL_CELLS
    for label in ("speed", "mode", "clutch", "gear"):
        assert len(_strip(text, label)) == cells, label
    clutch = _strip(text, "clutch")
    for state, pct in (("open", r.clutch_open_time_pct), ("slipping", r.clutch_slip_time_pct),
                       ("locked", r.clutch_locked_time_pct)):
        assert abs(clutch.count(CLUTCH_GLYPHS[state]) - pct / 100 * cells) < 1.0, state


@pytest.mark.parametrize("strategy", ["hybrid", "ice"])
def test_every_mode_of_the_result_is_in_the_legend(results, strategy):
    r = results[strategy]
    legend = [str(line) for line in timeline_lines(r, 60)]
    legend_text = "\n".join(legend[legend.index(next(x for x in legend if x.startswith("mode    "))):])
    for mode, seconds in r.mode_time_s.items():
        share = f"{100 * seconds / r.duration_s:.1f} %"
        assert f"{MODE_GLYPHS[mode]} {mode} {share}" in legend_text, mode


@pytest.mark.parametrize("width", WIDTHS)
def test_nothing_breaks_at_any_width(results, width):
    text = render(results["hybrid"], width, events_shown=None)
    lines = text.splitlines()
    assert max(len(line) for line in lines) <= width
    assert "…" not in text  # no cell cut short
    assert f"events ({len(results['hybrid'].events)} of {len(results['hybrid'].events)})" in text
    for title in ("hybrid_hev run", "timeline", "clutch phases", "time in mode", "transitions per edge"):
        assert title in text


def test_report_shows_every_edge_count_and_the_brackets_of_labels(results):
    r = results["hybrid"]
    text = render(r, 200)
    assert "time [s]" in text and "t [s]" in text  # no unit taken for markup
    for name, n in r.edge_counts.items():
        _, edge = name.split(": ", 1)
        assert re.search(re.escape(edge) + r"\s*│\s*" + str(n) + r" │", text), edge


# --- command line: plain output and widths ---------------------------------------------------------

def test_run_colours_a_terminal_but_not_with_plain_or_no_color(monkeypatch, capsys):
    monkeypatch.setenv("FORCE_COLOR", "1")
    monkeypatch.delenv("NO_COLOR", raising=False)
    assert main(["run", "eudc", "--lambda", "2.6"]) == 0
    assert ESCAPE.search(capsys.readouterr().out)  # the control: a terminal gets colour
    assert main(["run", "eudc", "--lambda", "2.6", "--plain"]) == 0
    plain = capsys.readouterr().out
    assert not ESCAPE.search(plain) and "clutch" in plain
    monkeypatch.setenv("NO_COLOR", "1")
    assert main(["run", "eudc", "--lambda", "2.6"]) == 0
    assert not ESCAPE.search(capsys.readouterr().out)


def test_run_follows_columns_down_to_60(monkeypatch, capsys):
    monkeypatch.setenv("COLUMNS", "60")
    assert main(["run", "eudc", "--lambda", "2.6", "--events-shown", "all"]) == 0
    out = capsys.readouterr().out
    assert not ESCAPE.search(out)  # not a terminal
    assert max(len(line) for line in out.splitlines()) <= 60
    assert len(_strip(out, "mode")) == 60 - LABEL_CELLS


def test_events_shown_takes_a_count_or_all(capsys):
    assert main(["run", "eudc", "--lambda", "2.6", "--events-shown", "3"]) == 0
    assert re.search(r"events \(3 of \d+\)", capsys.readouterr().out)
    assert main(["run", "eudc", "--lambda", "2.6", "--events-shown", "some"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --events-shown")


def test_compare_plain_has_no_escape_codes_on_a_terminal(monkeypatch, capsys):
    monkeypatch.setenv("FORCE_COLOR", "1")
    monkeypatch.delenv("NO_COLOR", raising=False)
    assert main(["compare", "eudc", "--plain"]) == 0
    out = capsys.readouterr().out
    assert not ESCAPE.search(out) and "Table 3.2 clutch couplings" in out


def test_summary_gives_the_emissions_before_and_after_the_catalyst_and_the_start(results):
    r = results["hybrid"]
    text = render(r, 100)
    after = " / ".join(f"{r.emissions_g_per_km[k]:.3f}" for k in ("co", "hc", "nox"))
    before = " / ".join(f"{r.emissions_before_cat_g_per_km[k]:.3f}" for k in ("co", "hc", "nox"))
    start = "cold" if r.cold_start else "hot"
    assert re.search(rf"CO / HC / NOx after catalyst +{re.escape(after)} g/km \({start} start\)", text)
    assert re.search(rf"CO / HC / NOx before catalyst +{re.escape(before)} g/km", text)
