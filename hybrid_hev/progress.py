"""A progress bar on stderr for runs, calibrations and comparisons that last longer than a second.

``RunProgress`` is the ``on_progress`` callback of :class:`hybrid_hev.simulate.Simulation`: it shows
the running simulation's cycle and strategy, the simulated seconds of the cycle, the events so far and
how many simulations the command has run (a calibration runs up to 12).
"""

from __future__ import annotations

import time

from rich.console import Console
from rich.progress import BarColumn, Progress, TaskID, TextColumn, TimeElapsedColumn

__all__ = ["RunProgress", "DELAY_S"]

DELAY_S = 1.0  # wall time before the bar appears [s]


class _DelayedProgress(Progress):
    """A Progress that renders nothing until ``delay_s`` after it was made."""

    def __init__(self, *columns, delay_s: float, **options):
        self._visible_from = time.monotonic() + delay_s
        super().__init__(*columns, **options)

    def get_renderables(self):
        if time.monotonic() >= self._visible_from:
            yield from super().get_renderables()


class RunProgress:
    """Context manager and ``on_progress`` callback. Shows nothing before ``delay_s`` (default
    DELAY_S) of wall time, when
    disabled, or when ``console`` is not a terminal; the bar is cleared when the work ends. Until the
    first simulation reports (the first one in a process compiles the integrator) it says "starting"."""

    def __init__(self, console: Console | None = None, enabled: bool = True, delay_s: float | None = None):
        self.console = console or Console(stderr=True)
        self.enabled = enabled and self.console.is_terminal
        self.delay_s = DELAY_S if delay_s is None else delay_s
        self.runs = 0
        self._current = None
        self._progress: _DelayedProgress | None = None
        self._task: TaskID | None = None

    def __enter__(self) -> "RunProgress":
        if self.enabled:
            self._progress = _DelayedProgress(
                TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[simulated]}"),
                TextColumn("{task.fields[events]} events"), TimeElapsedColumn(),
                console=self.console, transient=True, refresh_per_second=4, delay_s=self.delay_s)
            self._task = self._progress.add_task("starting", total=None, simulated="", events=0)
            self._progress.start()
        return self

    def __exit__(self, *exc) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None

    def __call__(self, sim) -> None:
        if sim is not self._current:
            self._current = sim
            self.runs += 1
        if self._progress is None:
            return
        t0 = float(sim.cycle.time_s[0])
        lam = f" lambda {sim.vehicle.supervisor.ecms_lambda:.3g}" if sim.strategy == "hybrid" else ""
        self._progress.update(self._task, description=f"{sim.cycle.name} {sim.strategy}{lam} (run {self.runs})",
                              completed=sim.t - t0, total=sim.t_end - t0, events=len(sim.log),
                              simulated=f"{sim.t - t0:.0f}/{sim.t_end - t0:.0f} s simulated")
