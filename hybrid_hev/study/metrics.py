"""The clutch and energy metrics a study records for one run (thesis Tables 3.1-3.4)."""

from __future__ import annotations

import math

from ..result import Result

__all__ = ["METRICS", "run_metrics"]

# name: (unit, description); the order is the order of the summary table and the CSV columns
METRICS = {
    "clutch_couplings": ("-", "lock-ups of the clutch (Table 3.2)"),
    "clutch_slip_time_s": ("s", "time the clutch slips"),
    "clutch_locked_time_s": ("s", "time the clutch is locked"),
    "clutch_closed_pct": ("%", "share of the cycle slipping or locked (Table 3.1)"),
    "clutch_dissipated_energy_j": ("J", "slip dissipation and lock-up losses (Table 3.3)"),
    "energy_per_coupling_j": ("J", "dissipated energy per coupling (none without couplings)"),
    "peak_slip_speed_rad_s": ("rad/s", "largest slip speed of any coupling"),
    "fuel_kg": ("kg", "fuel burnt"),
    "fuel_l_per_100km": ("L/100 km", "fuel consumption (Table 3.4)"),
    "soc_drift": ("-", "SOC at the end minus SOC at the start"),
    "ecms_lambda": ("-", "ECMS equivalence factor used (hybrid only)"),
    "lambda_calibration_runs": ("-", "whole-cycle runs the lambda calibration took"),
}


def run_metrics(result: Result) -> dict[str, float | int | None]:
    """The metrics of ``result``, JSON-ready: a value that does not exist (0/0) is ``None``."""
    slip_s = result.clutch_slip_time_pct * result.duration_s / 100.0
    locked_s = result.clutch_locked_time_pct * result.duration_s / 100.0
    n = result.clutch_couplings
    values = {
        "clutch_couplings": n,
        "clutch_slip_time_s": slip_s,
        "clutch_locked_time_s": locked_s,
        "clutch_closed_pct": result.clutch_slip_time_pct + result.clutch_locked_time_pct,
        "clutch_dissipated_energy_j": result.clutch_dissipated_energy_j,
        "energy_per_coupling_j": result.clutch_dissipated_energy_j / n if n else None,
        "peak_slip_speed_rad_s": max((c.peak_slip_rad_s for c in result.couplings), default=0.0),
        "fuel_kg": result.fuel_kg,
        "fuel_l_per_100km": result.fuel_l_per_100km,
        "soc_drift": result.soc_final - result.soc_initial,
        "ecms_lambda": result.ecms_lambda,
        "lambda_calibration_runs": result.lambda_calibration_runs,
    }
    return {k: _finite(v) for k, v in values.items()}


def _finite(value):
    if value is None or isinstance(value, int):
        return value
    value = float(value)
    return value if math.isfinite(value) else None
