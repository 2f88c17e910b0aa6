"""Figures: every one of thesis Figures 3.1-3.14's kinds plus the mode timeline, as non-empty PNGs whose
axes carry units; compare pairs the hybrid (a) with the ICE car (b); without matplotlib, one line that
says how to install it."""

import re
import sys

import pytest

import hybrid_hev as hh
from hybrid_hev.cli import main

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from hybrid_hev.plots import FIGURES, figure

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
UNIT = re.compile(r"\[[^\]]+\]$")
# the thesis's figures and what each of ours shows
EXPECTED = {"speed", "soc", "torque", "propeller_shaft", "drive_shaft", "clutch_state", "clutch_durations",
            "clutch_power", "mode_timeline"}


def test_the_figure_set_is_the_thesis_set_plus_the_mode_timeline():
    assert set(FIGURES) == EXPECTED


def test_run_ftp75_plot_writes_every_figure(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "ftp75", "--lambda", "2.6", "--quiet", "--plot", str(out)]) == 0
    assert capsys.readouterr().out == ""
    written = {p.name for p in out.iterdir()}
    assert written == {f"ftp75_hybrid_{name}.png" for name in EXPECTED}
    for path in out.iterdir():
        data = path.read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000, path.name


@pytest.fixture(scope="module")
def pair():
    return [("(a) hybrid", hh.simulate("eudc", ecms_lambda=2.6)), ("(b) ice", hh.simulate("eudc", strategy="ice"))]


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_axes_carries_units_and_each_panel_its_car(pair, name):
    fig = figure(name, pair)
    axes = fig.get_axes()
    assert [ax.get_title(loc="left") for ax in axes] == ["(a) hybrid", "(b) ice"]
    for ax in axes:
        assert UNIT.search(ax.get_xlabel()), (name, ax.get_xlabel())
        assert UNIT.search(ax.get_ylabel()), (name, ax.get_ylabel())
        assert ax.has_data()


def test_clutch_duration_bars_are_the_clutch_phases(pair):
    from hybrid_hev.timeline import clutch_phases

    fig = figure("clutch_durations", pair)
    for ax, (_, r) in zip(fig.get_axes(), pair):
        heights = sorted(bar.get_height() for bar in ax.patches)
        assert heights == pytest.approx(sorted(p.duration_s for p in clutch_phases(r)))


def test_compare_plot_pairs_hybrid_and_ice(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "eudc", "--quiet", "--plot", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {f"eudc_{name}.png" for name in EXPECTED}


def test_without_matplotlib_plot_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now fails
    out = tmp_path / "figures"
    assert main(["run", "eudc", "--plot", str(out)]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and 'pip install "hybrid_hev[plot]"' in err[0]
    assert captured.out == "" and not out.exists()


def test_plot_into_a_file_is_a_one_line_error_before_the_run(tmp_path, capsys):
    target = tmp_path / "a_file"
    target.write_text("x")
    assert main(["run", "eudc", "--plot", str(target), "--json", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a directory" in err[0]
    assert not (tmp_path / "r.json").exists()
