"""The progress hook of the simulation loop and the progress bar on stderr."""

import io

import pytest
from rich.console import Console

import hybrid_hev as hh
from hybrid_hev.calibration import calibrate_lambda
from hybrid_hev.cli import main
from hybrid_hev.progress import RunProgress
from hybrid_hev.simulate import Simulation


def test_the_hook_sees_simulated_time_advance_to_the_end():
    seen = []
    cycle, vehicle = hh.load_cycle("eudc"), hh.load_vehicle()
    sim = Simulation(cycle, vehicle, "ice", on_progress=lambda s: seen.append((s.t, len(s.log))))
    sim.run()
    times = [t for t, _ in seen]
    assert times == sorted(times) and times[-1] == sim.t_end
    assert len(seen) == sim.stats["advance_calls"]  # once per integration stretch
    assert seen[-1][1] == len(sim.log)
    without = Simulation(cycle, vehicle, "ice").run()
    assert without.x.tolist() == sim.x.tolist()  # the hook observes, it changes nothing


def _terminal():
    return Console(file=io.StringIO(), force_terminal=True, width=120)


def test_the_bar_shows_simulated_seconds_and_events():
    console = _terminal()
    with RunProgress(console, delay_s=0.0) as progress:
        r = hh.simulate("eudc", strategy="ice", on_progress=progress)
    out = console.file.getvalue()
    assert "400/400 s simulated" in out and f"{len(r.events)} events" in out and "eudc ice" in out
    assert progress.runs == 1


def test_a_calibration_shows_each_of_its_simulations():
    console = _terminal()
    with RunProgress(console, delay_s=0.0) as progress:
        cal = calibrate_lambda(hh.load_vehicle(), hh.load_cycle("eudc"), tolerance=0.0031,
                               on_progress=progress)
    assert progress.runs == cal.simulations >= 2
    assert f"(run {cal.simulations})" in console.file.getvalue()


@pytest.mark.parametrize("console, delay", [(Console(file=io.StringIO(), force_terminal=False), 0.0),
                                            (_terminal(), 600.0)])
def test_nothing_is_shown_off_a_terminal_or_before_the_delay(console, delay):
    with RunProgress(console, delay_s=delay) as progress:
        hh.simulate("eudc", strategy="ice", on_progress=progress)
    assert "simulated" not in console.file.getvalue()


def test_a_run_shows_the_bar_on_stderr_unless_quiet_or_plain(monkeypatch, capsys):
    monkeypatch.setenv("FORCE_COLOR", "1")  # stderr counts as a terminal
    monkeypatch.setattr("hybrid_hev.progress.DELAY_S", 0.0)
    assert main(["run", "eudc", "--strategy", "ice", "--events-shown", "0"]) == 0
    captured = capsys.readouterr()
    assert "400/400 s simulated" in captured.err and "simulated" not in captured.out
    assert main(["run", "eudc", "--strategy", "ice", "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""
    assert main(["run", "eudc", "--strategy", "ice", "--plain"]) == 0
    assert capsys.readouterr().err == ""  # plain: no escape codes anywhere, so no bar
