"""The columnar trace of a run: numpy arrays by column name, with units in the names."""

from __future__ import annotations

import numba as nb
import numpy as np

from .layout import (AUX_NAMES, CLUTCH_NAMES, D_CLUTCH, D_GEAR, D_MODE, N_AUX, N_STATE, STATE_NAMES, X_W_F,
                     X_W_T, X_W_W, X_SOC)
from .model import evaluate
from .physics.tables import cycle_reference

__all__ = ["Trace", "TraceRows"]

_BLOCK_ROWS = 8192


class TraceRows:
    """The sampled rows (t, x, d, q) of a run as they are recorded, in preallocated blocks (no per-row
    objects): the first of ``expected_rows`` rows (at least ``block_rows``), the others of
    ``block_rows``. :meth:`arrays` joins them into one block; a run that fills only the first is
    handed out without a copy."""

    def __init__(self, n_state: int, n_discrete: int, n_memory: int, block_rows: int = _BLOCK_ROWS,
                 expected_rows: int = 0):
        self._shapes = (n_state, n_discrete, n_memory)
        self._block_rows = block_rows
        self._next_rows = max(block_rows, expected_rows)   # rows of the next block opened
        self._blocks: list[tuple[np.ndarray, ...]] = []   # filled blocks, of any length
        self._block: tuple[np.ndarray, ...] | None = None  # the block being filled ...
        self._n = 0                                        # ... and its rows in use

    def append(self, t: float, x: np.ndarray, d: np.ndarray, q: np.ndarray) -> None:
        """One row."""
        if self._block is None or self._n == self._block[0].shape[0]:
            self._open_block()
        bt, bx, bd, bq = self._block
        n = self._n
        bt[n] = t
        bx[n] = x
        bd[n] = d
        bq[n] = q
        self._n = n + 1

    def free_rows(self, at_least: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Views (t, x) of the free rows of the block being filled, at least ``at_least`` of them (a
        new block if fewer are left), for a writer that fills them in place; :meth:`take` keeps
        those it filled."""
        if self._block is None or self._block[0].shape[0] - self._n < at_least:
            self._open_block(at_least)
        return self._block[0][self._n:], self._block[1][self._n:]

    def take(self, n_rows: int, d: np.ndarray, q: np.ndarray) -> None:
        """Keep the first ``n_rows`` rows filled in place since :meth:`free_rows`, all with discrete
        state ``d`` and memory ``q``."""
        if n_rows:
            _, _, bd, bq = self._block
            bd[self._n:self._n + n_rows] = d
            bq[self._n:self._n + n_rows] = q
            self._n += n_rows

    def _open_block(self, at_least: int = 1) -> None:
        """Close the block being filled, if any, and start an empty one of at least ``at_least`` rows."""
        self._close_block()
        n, (nx, nd, nq) = max(self._next_rows, at_least), self._shapes
        self._next_rows = self._block_rows
        self._block = (np.empty(n), np.empty((n, nx)), np.empty((n, nd), dtype=np.int64), np.empty((n, nq)))

    def _close_block(self) -> None:
        if self._block is not None and self._n:
            self._blocks.append(tuple(a[:self._n] for a in self._block))
        self._block, self._n = None, 0

    def __len__(self) -> int:
        return sum(b[0].shape[0] for b in self._blocks) + self._n

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(t, x, d, q), every row in the order recorded. The blocks are joined in place: the rows
        are held once afterwards."""
        self._close_block()
        if not self._blocks:
            nx, nd, nq = self._shapes
            return np.empty(0), np.empty((0, nx)), np.empty((0, nd), dtype=np.int64), np.empty((0, nq))
        if len(self._blocks) != 1:
            self._blocks = [tuple(np.concatenate([b[i] for b in self._blocks]) for i in range(4))]
        return self._blocks[0]


@nb.njit(cache=True, error_model="numpy")
def _auxiliary(ts, xs, ds, qs, p, data):
    n = ts.shape[0]
    out = np.empty((n, N_AUX))
    dxdt = np.empty(N_STATE)
    sig = np.empty(16)
    aux = np.empty(16)
    for k in range(n):
        evaluate(ts[k], xs[k], ds[k], qs[k], p, data, dxdt, sig, aux)
        out[k, :] = aux[:N_AUX]
    return out


@nb.njit(cache=True, error_model="numpy")
def _reference_speed(ts, data):
    """The drive cycle's reference speed [m/s] at each time, as the flow reads it."""
    out = np.empty(ts.shape[0])
    for k in range(ts.shape[0]):
        out[k] = cycle_reference(data, ts[k])[0]
    return out


class Trace:
    """Sampled run: a row every output step plus the rows just before and after each event.

    ``trace["speed_kmh"]``, ``trace.columns``; ``trace.uniform`` masks the regular output-step rows.
    ``params`` is the run's :func:`hybrid_hev.parameter_record.parameter_record`. The model's
    auxiliary outputs (torques, powers, ...; ``AUX_NAMES``) take a flow evaluation per row: they are
    computed when one of them is first read.
    """

    def __init__(self, t, x, d, q, params, cycle_data, mode_names: dict[int, str], output_step_s: float):
        if np.any(np.diff(t) < 0.0):  # the simulator records in time order; others may not
            order = np.argsort(t, kind="stable")
            t, x, d, q = t[order], x[order], d[order], q[order]
        self._aux_inputs = (t, x, d, q, params, cycle_data)  # what the auxiliary outputs are computed from
        p = params[0]
        cols: dict[str, np.ndarray | None] = {"t_s": t}
        for i, name in enumerate(STATE_NAMES):
            cols[name] = x[:, i]
        cols.update(dict.fromkeys(AUX_NAMES))  # not computed yet
        cols["speed_kmh"] = x[:, X_W_W] * p["vehicle_wheel_radius_m"] * 3.6
        cols["ref_speed_kmh"] = _reference_speed(t, cycle_data) * 3.6
        cols["speed_error_kmh"] = cols["speed_kmh"] - cols["ref_speed_kmh"]
        # speed differences across the flexible shafts, their twist rates (thesis Figures 3.5-3.8)
        cols["prop_shaft_speed_diff_rad_s"] = x[:, X_W_T] - p["final_drive_ratio"] * x[:, X_W_F]
        cols["drive_shaft_speed_diff_rad_s"] = x[:, X_W_F] - x[:, X_W_W]
        cols["soc"] = x[:, X_SOC]
        cols["mode"] = d[:, D_MODE].astype(np.int64)
        cols["clutch"] = d[:, D_CLUTCH].astype(np.int64)
        cols["gear"] = d[:, D_GEAR].astype(np.int64)
        self._cols = cols
        self.mode_names = dict(mode_names)
        self.clutch_names = dict(enumerate(CLUTCH_NAMES))
        phase = np.abs(t / output_step_s - np.round(t / output_step_s))
        first = np.r_[True, np.diff(t) > 0]
        self.uniform = (phase < 1e-6) & first

    @property
    def columns(self) -> list[str]:
        return list(self._cols)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            column = self._cols[name]
        except KeyError:
            raise KeyError(f"no trace column '{name}'; columns: {', '.join(self._cols)}") from None
        if column is None:  # an auxiliary output, not computed yet: compute them all
            aux = _auxiliary(*self._aux_inputs)
            self._cols.update((n, aux[:, i]) for i, n in enumerate(AUX_NAMES))
            column = self._cols[name]
        return column

    def __len__(self) -> int:
        return self._cols["t_s"].shape[0]
