"""The columnar trace of a run: numpy arrays by column name, with units in the names."""

from __future__ import annotations

import numba as nb
import numpy as np

from .layout import (AUX_NAMES, CLUTCH_NAMES, D_CLUTCH, D_GEAR, D_MODE, N_AUX, N_STATE, STATE_NAMES, X_W_F,
                     X_W_T, X_W_W, X_SOC)
from .model import evaluate

__all__ = ["Trace"]


@nb.njit(cache=True)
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


class Trace:
    """Sampled run: a row every output step plus the rows just before and after each event.

    ``trace["speed_kmh"]``, ``trace.columns``; ``trace.uniform`` masks the regular output-step rows.
    """

    def __init__(self, t, x, d, q, p, cycle_data, mode_names: dict[int, str], output_step_s: float):
        order = np.argsort(t, kind="stable")
        t, x, d, q = t[order], x[order], d[order], q[order]
        aux = _auxiliary(t, x, d, q, p, cycle_data)
        cols: dict[str, np.ndarray] = {"t_s": t}
        for i, name in enumerate(STATE_NAMES):
            cols[name] = x[:, i]
        for i, name in enumerate(AUX_NAMES):
            cols[name] = aux[:, i]
        cols["speed_kmh"] = x[:, X_W_W] * p.vehicle_wheel_radius_m * 3.6
        cols["ref_speed_kmh"] = cols["v_ref_mps"] * 3.6
        cols["speed_error_kmh"] = cols["speed_kmh"] - cols["ref_speed_kmh"]
        # speed differences across the flexible shafts, their twist rates (thesis Figures 3.5-3.8)
        cols["prop_shaft_speed_diff_rad_s"] = x[:, X_W_T] - p.final_drive_ratio * x[:, X_W_F]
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
            return self._cols[name]
        except KeyError:
            raise KeyError(f"no trace column '{name}'; columns: {', '.join(self._cols)}") from None

    def __len__(self) -> int:
        return self._cols["t_s"].shape[0]
