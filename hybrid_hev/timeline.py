"""Timelines of a run: the powertrain mode, the clutch state and the gear as piecewise-constant
segments over the cycle, taken from the event log (the single source of every report).

The first sample of the trace gives the state at the start of the cycle; every event changes it.
"""

from __future__ import annotations

from dataclasses import dataclass

from .result import Result

__all__ = ["Segment", "mode_segments", "clutch_segments", "gear_segments", "clutch_phases", "time_in"]

NEUTRAL = "neutral"


@dataclass(frozen=True)
class Segment:
    """The state ``state`` held from ``start_s`` to ``end_s`` [s]."""

    start_s: float
    end_s: float
    state: str

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


def _segments(result: Result, initial: str, changes) -> list[Segment]:
    """Segments from the initial state and the (time, new state) changes, merging repeats."""
    t = result.trace["t_s"]
    start, end = float(t[0]), float(t[-1])
    out: list[Segment] = []
    state = initial
    for time, new in changes:
        if new != state:
            if time > start:
                out.append(Segment(start, time, state))
            start, state = time, new
    if end > start or not out:
        out.append(Segment(start, end, state))
    return out


def _powertrain(result: Result):
    """(time, mode, clutch) of every powertrain transition (kinds ``mode`` and ``clutch``)."""
    for e in result.events:
        if e.kind in ("mode", "clutch"):
            mode, clutch = e.target.rsplit("/", 1)
            yield e.t, mode, clutch


def mode_segments(result: Result) -> list[Segment]:
    """The powertrain mode over the cycle (thesis Table 2.3 names)."""
    initial = result.trace.mode_names[int(result.trace["mode"][0])]
    return _segments(result, initial, ((t, mode) for t, mode, _ in _powertrain(result)))


def clutch_segments(result: Result) -> list[Segment]:
    """The clutch state over the cycle: ``open``, ``slipping`` or ``locked``."""
    initial = result.trace.clutch_names[int(result.trace["clutch"][0])]
    return _segments(result, initial, ((t, clutch) for t, _, clutch in _powertrain(result)))


def gear_segments(result: Result) -> list[Segment]:
    """The engaged gear over the cycle: ``neutral``, ``gear 1``, ... (the gearbox's locations)."""
    gear = int(result.trace["gear"][0])
    initial = NEUTRAL if gear == 0 else f"gear {gear}"
    return _segments(result, initial, ((e.t, e.target) for e in result.events if e.kind == "gear"))


def clutch_phases(result: Result) -> list[Segment]:
    """Alternating ``decoupled`` (open) and ``coupled`` (slipping or locked) phases, as the bars of
    thesis Figures 3.11-3.12."""
    merged: list[Segment] = []
    for s in clutch_segments(result):
        state = "decoupled" if s.state == "open" else "coupled"
        if merged and merged[-1].state == state:
            merged[-1] = Segment(merged[-1].start_s, s.end_s, state)
        else:
            merged.append(Segment(s.start_s, s.end_s, state))
    return merged


def time_in(segments: list[Segment]) -> dict[str, float]:
    """Total time in each state [s], in order of first appearance."""
    out: dict[str, float] = {}
    for s in segments:
        out[s.state] = out.get(s.state, 0.0) + s.duration_s
    return out
