"""The event log: one typed record per discrete transition, the single source for every report."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .layout import STATE_NAMES, X_E_SLIP, X_W_E, X_W_IN

__all__ = ["Event", "EventLog", "ClutchCoupling"]

@dataclass(frozen=True, slots=True)
class Event:
    """A transition at time ``t`` [s]: ``kind`` (mode, clutch, gear, em_sync, engine_start or engine_stop), its edge label and guard,
    the locations before and after, the state before and after the reset and the energy the reset
    removed [J] (negative: supplied, as by the starter)."""

    t: float
    kind: str
    source: str
    target: str
    label: str
    guard: str
    state: np.ndarray = field(repr=False)
    state_before: np.ndarray = field(repr=False)
    energy_j: float = 0.0
    energy_kind: str = ""

    @property
    def slip_before_rad_s(self) -> float:
        """Clutch slip speed w_ICE - w_in just before the event [rad/s]."""
        return float(self.state_before[X_W_E] - self.state_before[X_W_IN])

    def value(self, name: str) -> float:
        """State value after the event by state name (see layout.STATE_NAMES)."""
        return float(self.state[STATE_NAMES.index(name)])


@dataclass(frozen=True)
class ClutchCoupling:
    """One clutch coupling, from the engagement command to lock-up."""

    engage_time_s: float
    lock_time_s: float
    slip_duration_s: float
    slip_energy_j: float
    lockup_loss_j: float
    peak_slip_rad_s: float


class EventLog:
    """Ordered list of :class:`Event` with filters and the clutch-coupling view."""

    def __init__(self) -> None:
        self._events: list[Event] = []

    def append(self, event: Event) -> None:
        self._events.append(event)

    def __len__(self) -> int:
        return len(self._events)

    def __iter__(self):
        return iter(self._events)

    def __getitem__(self, i):
        return self._events[i]

    def of_kind(self, kind: str) -> list[Event]:
        return [e for e in self._events if e.kind == kind]

    def lockups(self) -> list[Event]:
        """Clutch lock-up records (one per coupling)."""
        return [e for e in self._events if e.kind == "clutch" and e.target.endswith("/locked")]

    def couplings(self, peak_slip_between=None) -> list[ClutchCoupling]:
        """Every lock-up with the slip phase before it (none when it locked at matched speeds).

        ``peak_slip_between(t0, t1)`` may give the largest |slip| sampled inside a slip phase.
        """
        out: list[ClutchCoupling] = []
        slip_start: Event | None = None
        for e in self._events:
            if e.kind not in ("clutch", "mode"):
                continue
            src, dst = e.source.rsplit("/", 1)[1], e.target.rsplit("/", 1)[1]
            if e.kind == "mode":
                if dst == "open":
                    slip_start = None
                continue
            if dst == "slipping" and src != "slipping":
                slip_start = e
            elif dst == "open":
                slip_start = None
            elif dst == "locked":
                if slip_start is None:
                    out.append(ClutchCoupling(e.t, e.t, 0.0, 0.0, e.energy_j, abs(e.slip_before_rad_s)))
                else:
                    peak = abs(slip_start.slip_before_rad_s)
                    if peak_slip_between is not None:
                        peak = max(peak, peak_slip_between(slip_start.t, e.t))
                    out.append(ClutchCoupling(slip_start.t, e.t, e.t - slip_start.t,
                                              float(e.state_before[X_E_SLIP] - slip_start.state[X_E_SLIP]),
                                              e.energy_j, peak))
                slip_start = None
        return out
