"""Text strips across the terminal: a state timeline as one character per cell, a sparkline, a time
axis. Each returns a ``rich.text.Text`` exactly ``width`` cells wide, readable without colour.

A cell covers (t_end - t_start) / width seconds. A state strip gives each cell the state whose time
share so far is furthest behind its cells so far (largest deficit), so the number of cells of every
state follows its time share: within one cell for two or three states (the clutch), and the strip
still shows where in the cycle each state was held.
"""

from __future__ import annotations

import math

import numpy as np
from rich.text import Text

from .timeline import Segment

__all__ = ["state_cells", "state_strip", "sparkline", "time_axis"]

SPARK_LEVELS = "▁▂▃▄▅▆▇█"


def _time_per_cell(segments: list[Segment], states: list[str], t0: float, t1: float, width: int) -> np.ndarray:
    """(width, len(states)) time each state is held inside each cell [s]."""
    edges = np.linspace(t0, t1, width + 1)
    held = np.zeros((width, len(states)))
    column = {s: i for i, s in enumerate(states)}
    for seg in segments:
        a, b = max(seg.start_s, t0), min(seg.end_s, t1)
        if b <= a:
            continue
        overlap = np.clip(np.minimum(edges[1:], b) - np.maximum(edges[:-1], a), 0.0, None)
        held[:, column[seg.state]] += overlap
    return held


def state_cells(segments: list[Segment], width: int) -> list[str]:
    """The state shown in each of ``width`` cells (largest-deficit apportionment, see the module)."""
    if width < 1:
        raise ValueError(f"a strip needs at least one cell, got width {width}")
    states = list(dict.fromkeys(s.state for s in segments))
    t0, t1 = segments[0].start_s, segments[-1].end_s
    if t1 <= t0:
        return [segments[0].state] * width
    held = _time_per_cell(segments, states, t0, t1, width) * (width / (t1 - t0))  # in cells
    owed = np.zeros(len(states))
    cells: list[str] = []
    for k in range(width):
        owed += held[k]
        # the largest deficit; among equal deficits, the state held longest in this cell
        i = max(range(len(states)), key=lambda j: (round(owed[j], 9), held[k, j]))
        owed[i] -= 1.0
        cells.append(states[i])
    return cells


def state_strip(segments: list[Segment], width: int, glyphs: dict[str, str],
                styles: dict[str, str] | None = None) -> Text:
    """One cell per character: the glyph of its state, styled by ``styles`` when given."""
    text = Text(no_wrap=True, overflow="crop")
    cells = state_cells(segments, width)
    k = 0
    while k < width:  # runs of one state as one span
        j = k
        while j < width and cells[j] == cells[k]:
            j += 1
        text.append(glyphs[cells[k]] * (j - k), style=(styles or {}).get(cells[k], ""))
        k = j
    return text


def sparkline(t: np.ndarray, values: np.ndarray, width: int, t0: float, t1: float, top: float | None = None,
              style: str = "") -> Text:
    """The mean of ``values`` inside each cell as one of eight block heights, 0 to ``top`` (default: max)."""
    edges = np.linspace(t0, t1, width + 1)
    cell = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, width - 1)
    sums = np.bincount(cell, weights=values, minlength=width)
    counts = np.bincount(cell, minlength=width)
    means = np.divide(sums, counts, out=np.zeros(width), where=counts > 0)
    # a cell without a sample takes the sample nearest its centre
    empty = counts == 0
    if empty.any():
        centres = 0.5 * (edges[:-1] + edges[1:])
        means[empty] = np.interp(centres[empty], t, values)
    top = float(means.max()) if top is None else top
    if top <= 0:
        levels = np.zeros(width, dtype=int)
    else:
        levels = np.clip(np.round(means / top * (len(SPARK_LEVELS) - 1)), 0, len(SPARK_LEVELS) - 1).astype(int)
    return Text("".join(SPARK_LEVELS[i] for i in levels), style=style, no_wrap=True, overflow="crop")


def _tick_step(span: float, width: int, label_cells: int) -> float:
    """A 1-2-5 step in seconds that leaves at least ``label_cells`` cells between ticks."""
    raw = span * label_cells / width
    magnitude = 10.0 ** math.floor(math.log10(raw))
    for factor in (1.0, 2.0, 5.0, 10.0):
        if factor * magnitude >= raw:
            return factor * magnitude
    return 10.0 * magnitude


def time_axis(t0: float, t1: float, width: int) -> tuple[Text, Text]:
    """Tick marks and their labels [s] under a strip of ``width`` cells: two lines."""
    marks = [" "] * width
    labels = [" "] * width
    span = t1 - t0
    if span <= 0:
        return Text("".join(marks)), Text("".join(labels))
    longest = len(f"{t1:.0f}") + 2
    step = _tick_step(span, width, longest + 2)
    first = math.ceil(t0 / step) * step
    for tick in np.arange(first, t1 + 0.5 * step, step):
        if tick > t1 + 1e-9:
            break
        pos = min(int((tick - t0) / span * width), width - 1)
        marks[pos] = "╵"
        label = f"{tick:.0f}"
        at = min(max(pos - len(label) // 2, 0), width - len(label))
        if all(c == " " for c in labels[max(at - 1, 0):at + len(label) + 1]):
            labels[at:at + len(label)] = label
    return Text("".join(marks), no_wrap=True), Text("".join(labels), no_wrap=True)
