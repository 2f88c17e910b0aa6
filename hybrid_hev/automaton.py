"""The hybrid automaton: locations, guarded edges with resets, assembled into a networkx graph.

Components run in parallel and share the discrete state:
- ``powertrain``: location = powertrain mode (thesis Table 2.3) x clutch substate;
- ``gearbox``: neutral or gear 1..5 (a shift passes through neutral while synchronizing);
- ``em_sync``: synchronizer 1 between the EM and the input shaft, open or engaged.

An edge is enabled when its discrete precondition holds and its guard is positive. The guard is a
conjunction of :class:`Condition` terms on the compiled model's signals, each a zero-crossing function
``sign * (signal - threshold)``. Thresholds are resolved from parameters and event memory when the
location is entered, so the compiled integrator sees only numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Callable

import numpy as np

from .layout import CLUTCH_NAMES, CLUTCH_OPEN, D_CLUTCH, D_EM_SYNC, D_GEAR, D_MODE, SIGNAL_NAMES, SIGNAL_UNITS

if TYPE_CHECKING:
    import networkx as nx

__all__ = ["Condition", "Edge", "Mode", "Rule", "Automaton", "GuardArrays", "COMPONENTS", "dominated_edges"]

COMPONENTS = ("powertrain", "gearbox", "em_sync")

Threshold = Callable[[object, np.ndarray, np.ndarray], float]


@dataclass(frozen=True)
class Condition:
    """``signal op threshold``; ``op`` is "<" or ">". The zero-crossing function is
    ``sign * (signal - threshold)`` with sign +1 for ">" and -1 for "<".

    ``implies`` lists conditions that hold whenever this one does, for every valid parameter set (the
    parameter validation guarantees the threshold order); :func:`dominated_edges` uses them.
    ``reads_memory`` says that the threshold reads the event memory ``q``; one that does not depends
    on the parameters and the discrete state alone, and is resolved once per discrete state.
    """

    signal: int
    op: str
    threshold: Threshold
    text: str
    implies: tuple["Condition", ...] = ()
    reads_memory: bool = False

    @property
    def sign(self) -> float:
        return 1.0 if self.op == ">" else -1.0

    def describe(self, params=None, q=None, d=None) -> str:
        name, unit = SIGNAL_NAMES[self.signal], SIGNAL_UNITS[self.signal]
        if params is None:
            return f"{name} {self.op} {self.text}"
        try:
            value = self.threshold(params, q, d)
            return f"{name} {self.op} {self.text} ({value:.4g} {unit})".replace(" )", ")")
        except (TypeError, IndexError):
            return f"{name} {self.op} {self.text}"


@dataclass(frozen=True)
class Mode:
    """A powertrain mode and its actuator pattern (thesis Table 2.3)."""

    number: int
    name: str
    role: str
    clutch_on: bool
    throttle: str   # "0" or "> 0"
    em_voltage: str  # "0" or "> 0"
    em: int         # 1 motor, 0 off, -1 generator
    ice: int        # 1 on, 0 off

    @property
    def clutch_substates(self) -> tuple[int, ...]:
        return (0, 1, 2) if self.clutch_on else (CLUTCH_OPEN,)


@dataclass(frozen=True)
class Rule:
    """An outgoing mode rule of thesis 2.6.1.1: to ``target`` when all ``conditions`` hold."""

    target: str
    conditions: tuple[Condition, ...]
    priority: int
    label: str
    strategies: tuple[str, ...] = ("hybrid", "ice", "electric")
    reset: Callable | None = None
    clutch_substates: tuple[int, ...] | None = None  # of a clutch-on source mode; None: every substate


@dataclass(frozen=True)
class Edge:
    """A transition of one component, from ``source`` to ``target`` location.

    ``when`` is the discrete precondition (checked at events); ``conditions`` the continuous guard;
    ``reset(sim, edge)`` maps the state across and logs what it did.
    """

    component: str
    source: str
    target: str
    label: str
    priority: int
    conditions: tuple[Condition, ...] = ()
    reset: Callable | None = None
    when: Callable[[np.ndarray], bool] | None = None
    when_text: str = ""

    @property
    def name(self) -> str:
        """Readable unique name: ``component: source -> target [label]``."""
        return f"{self.component}: {self.source} -> {self.target} [{self.label}]"

    def guard_text(self, params=None) -> str:
        parts = [self.when_text] if self.when_text else []
        parts += [c.describe(params) for c in self.conditions]
        return " and ".join(parts) if parts else "immediately"


def _implied(conditions: tuple[Condition, ...]) -> set[Condition]:
    closure, pending = set(), list(conditions)
    while pending:
        c = pending.pop()
        if c not in closure:
            closure.add(c)
            pending.extend(c.implies)
    return closure


def dominated_edges(edges: list[Edge]) -> list[tuple[Edge, Edge]]:
    """Edges that can never fire, each with the edge that always fires first: ``(dead, first)``.

    ``first`` leaves the same location with a higher priority (smaller number), has no discrete
    precondition or the same one, and its guard needs only conditions that ``dead``'s guard implies;
    so whenever ``dead``'s guard holds, ``first``'s holds too and wins the tie or has fired before.
    """
    out = []
    for e in edges:
        implied = _implied(e.conditions)
        for f in edges:
            if (f is not e and f.component == e.component and f.source == e.source and f.priority < e.priority
                    and (f.when is None or f.when is e.when) and set(f.conditions) <= implied):
                out.append((e, f))
                break
    return out


def powertrain_location(mode_name: str, clutch: int) -> str:
    return f"{mode_name}/{CLUTCH_NAMES[clutch]}"


def gearbox_location(gear: int) -> str:
    return "neutral" if gear == 0 else f"gear {gear}"


def em_sync_location(engaged: int) -> str:
    return "engaged" if engaged else "open"


class Automaton:
    """The assembled automaton of one strategy: modes, edges by component, and the graph."""

    def __init__(self, strategy: str, modes: dict[str, Mode], edges: list[Edge], initial: dict[str, str],
                 dominated: tuple[tuple[Edge, Edge], ...] = ()):
        self.strategy = strategy
        self.dominated = dominated  # (dead edge, edge that always fires first), left out of ``edges``
        self.modes = modes
        self.modes_by_number = {m.number: m for m in modes.values()}
        self.initial = initial
        self.edges = tuple(sorted(edges, key=lambda e: (COMPONENTS.index(e.component), e.priority, e.label)))
        self._by_source: dict[tuple[str, str], list[tuple[int, Edge]]] = {}
        for i, e in enumerate(self.edges):
            self._by_source.setdefault((e.component, e.source), []).append((i, e))
        self._guards_by_state: dict[bytes, GuardArrays] = {}

    def locations(self, component: str) -> list[str]:
        return [n[1] for n in self.graph.nodes if n[0] == component]

    def location_of(self, component: str, d: np.ndarray) -> str:
        if component == "powertrain":
            return powertrain_location(self.modes_by_number[int(d[D_MODE])].name, int(d[D_CLUTCH]))
        if component == "gearbox":
            return gearbox_location(int(d[D_GEAR]))
        return em_sync_location(int(d[D_EM_SYNC]))

    def assignment(self, component: str, location: str) -> tuple[tuple[int, int], ...]:
        """The (slot, value) pairs of the discrete state that put ``component`` in ``location``: the
        inverse of :meth:`location_of`."""
        if component == "powertrain":
            mode, clutch = location.rsplit("/", 1)
            return (D_MODE, self.modes[mode].number), (D_CLUTCH, CLUTCH_NAMES.index(clutch))
        if component == "gearbox":
            return ((D_GEAR, 0 if location == "neutral" else int(location.split()[1])),)
        return ((D_EM_SYNC, 1 if location == "engaged" else 0),)

    def enabled_candidates(self, d: np.ndarray) -> list[tuple[int, Edge]]:
        """Edges whose source is the current location and whose precondition holds, by priority."""
        out: list[tuple[int, Edge]] = []
        for component in COMPONENTS:
            here = self.location_of(component, d)
            for i, e in self._by_source.get((component, here), ()):
                if e.when is None or e.when(d):
                    out.append((i, e))
        return out

    def guards(self, d: np.ndarray) -> "GuardArrays":
        """The edges enabled in discrete state ``d`` and their guards as the integrator reads them, kept
        per discrete state (preconditions read ``d`` alone)."""
        key = d.tobytes()
        arrays = self._guards_by_state.get(key)
        if arrays is None:
            arrays = self._guards_by_state[key] = GuardArrays(self.enabled_candidates(d))
        return arrays

    @cached_property
    def graph(self) -> nx.MultiDiGraph:
        """Locations as nodes, edges as keyed edges (built on first use: a simulation needs no graph,
        and networkx takes a tenth of a second to import)."""
        import networkx as nx

        g = nx.MultiDiGraph(strategy=self.strategy)
        for m in self.modes.values():
            for c in m.clutch_substates:
                g.add_node(("powertrain", powertrain_location(m.name, c)), component="powertrain", mode=m.name,
                           mode_number=m.number, clutch=CLUTCH_NAMES[c], ice=m.ice, em=m.em)
        for gear in range(6):
            g.add_node(("gearbox", gearbox_location(gear)), component="gearbox")
        if "em_sync" in self.initial:  # a car without an EM has no synchronizer 1
            for s in (0, 1):
                g.add_node(("em_sync", em_sync_location(s)), component="em_sync")
        for i, e in enumerate(self.edges):
            g.add_edge((e.component, e.source), (e.component, e.target), key=i, label=e.label,
                       priority=e.priority, guard=e.guard_text())
        return g


class GuardArrays:
    """The guards of ``candidates`` (``(edge index, edge)`` by priority) as arrays: per edge and term the
    signal's index and the sign, per edge the number of terms; and each term's (edge, term, threshold
    function), from which a simulation resolves the thresholds: in ``fixed_terms`` those that depend on
    the parameters and the discrete state alone, in ``memory_terms`` those that read the event memory."""

    def __init__(self, candidates: list[tuple[int, Edge]]):
        self.candidates = candidates
        n = len(candidates)
        k = max([len(e.conditions) for _, e in candidates] + [1])
        self.index = np.zeros((n, k), dtype=np.int64)
        self.sign = np.zeros((n, k))
        self.nterm = np.zeros(n, dtype=np.int64)
        self.fixed_terms, self.memory_terms = [], []
        for i, (_, e) in enumerate(candidates):
            self.nterm[i] = len(e.conditions)
            for j, c in enumerate(e.conditions):
                self.index[i, j] = c.signal
                self.sign[i, j] = c.sign
                (self.memory_terms if c.reads_memory else self.fixed_terms).append((i, j, c.threshold))


def rule_table_markdown(automaton: Automaton, params=None) -> str:
    """The automaton's edges as Markdown tables, one per component, in priority order.

    With ``params`` (the compiled-model parameters) thresholds are shown with their values.
    """
    lines = []
    modes = ", ".join(f"{m.number} {m.name}" for m in automaton.modes.values())
    lines.append(f"Strategy `{automaton.strategy}`: modes {modes}.")
    lines.append("")
    for component in COMPONENTS:
        edges = [e for e in automaton.edges if e.component == component]
        if not edges:
            continue
        lines.append(f"#### {component}")
        lines.append("")
        lines.append("| from | to | priority | edge | guard | reset |")
        lines.append("| --- | --- | --- | --- | --- | --- |")
        for e in sorted(edges, key=lambda e: (e.source, e.priority, e.label)):
            reset = e.reset.__name__ if e.reset is not None else ""
            cells = (e.source, e.target, str(e.priority), e.label, e.guard_text(params), reset)
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        lines.append("")
    if automaton.dominated:
        lines.append("Left out because a higher-priority edge always fires first (`hybrid_hev.automaton.dominated_edges`):")
        lines.append("")
        for dead, first in automaton.dominated:
            lines.append(f"- `{dead.source}` [{dead.label}], by [{first.label}] ({first.priority} < {dead.priority})")
        lines.append("")
    return "\n".join(lines)
