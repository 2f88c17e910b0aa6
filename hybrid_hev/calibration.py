"""Charge-sustaining calibration of the ECMS equivalence factor lambda (thesis 2.6.1.2, future work 4).

The thesis tuned lambda by hand for each cycle until the battery ended where it started. Here
``calibrate_lambda`` does it: whole-cycle simulations of the hybrid strategy, a geometric search from
the vehicle's default lambda for a bracket of sign change of SOC_final - SOC_initial, then Brent's
method inside it, stopping when |SOC_final - SOC_initial| < tolerance.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass

from .drive_cycle import DriveCycle
from .layout import X_SOC
from .parameters import VehicleParameters
from .simulate import Simulation, SimulationError, SimulationOptions

__all__ = ["CalibrationError", "LambdaCalibration", "calibrate_lambda", "lambda_option"]

LAMBDA_RANGE = (0.5, 20.0)   # physical range of the equivalence factor [-]
_STEP = 1.1                  # geometric step of the bracket search


class CalibrationError(SimulationError):
    """No lambda in the physical range makes the hybrid charge-sustaining on this cycle."""


@dataclass(frozen=True)
class LambdaCalibration:
    """The calibrated lambda and every (lambda, SOC_final - SOC_initial) simulated on the way."""

    ecms_lambda: float
    soc_drift: float
    iterations: tuple[tuple[float, float], ...]

    @property
    def simulations(self) -> int:
        return len(self.iterations)


_CACHE: dict[tuple[str, str, float, SimulationOptions], LambdaCalibration] = {}


def _key(vehicle: VehicleParameters, cycle: DriveCycle) -> tuple[str, str]:
    v = hashlib.sha256(repr(vehicle.replace(**{"supervisor.ecms_lambda": 1.0})).encode()).hexdigest()
    c = hashlib.sha256(cycle.time_s.tobytes() + cycle.speed_mps.tobytes() + cycle.grade_rad.tobytes()).hexdigest()
    return v, c


def calibrate_lambda(vehicle: VehicleParameters, cycle: DriveCycle, tolerance: float = 0.002,
                     max_simulations: int = 12, options: SimulationOptions = SimulationOptions(),
                     on_progress: Callable[[Simulation], None] | None = None) -> LambdaCalibration:
    """The lambda for which the hybrid ends the cycle with |SOC_final - SOC_initial| < tolerance.

    Results are cached per vehicle (all parameters but lambda), cycle, tolerance and options.
    ``on_progress`` is handed to every simulation (see :class:`Simulation`).
    """
    key = (*_key(vehicle, cycle), tolerance, options)
    if key in _CACHE:
        return _CACHE[key]
    evaluated: list[tuple[float, float]] = []
    known: dict[float, float] = {}

    def drift(lam: float) -> float:
        if lam in known:  # Brent's method asks for its bracket ends again
            return known[lam]
        if len(evaluated) >= max_simulations:
            raise CalibrationError(f"{cycle.name}: no charge-sustaining lambda within {max_simulations} simulations; "
                                   f"tried (lambda, SOC drift): {_format(evaluated)}")
        sim = Simulation(cycle, vehicle.replace(**{"supervisor.ecms_lambda": lam}), "hybrid", options,
                         on_progress).run()
        value = float(sim.x[X_SOC] - sim.x_initial[X_SOC])
        evaluated.append((lam, value))
        known[lam] = value
        return value

    def done(lam: float, value: float) -> LambdaCalibration:
        result = LambdaCalibration(lam, value, tuple(evaluated))
        _CACHE[key] = result
        return result

    lo_limit, hi_limit = LAMBDA_RANGE
    a = min(max(vehicle.supervisor.ecms_lambda, lo_limit), hi_limit)
    fa = drift(a)
    if abs(fa) < tolerance:
        return done(a, fa)
    # a larger lambda makes electric energy dearer, so the battery ends fuller: search upwards when it
    # ends low, downwards when it ends high, until the drift changes sign
    step = _STEP if fa < 0.0 else 1.0 / _STEP
    while True:
        b = min(max(a * step, lo_limit), hi_limit)
        if b == a:
            raise CalibrationError(f"{cycle.name}: no lambda in {LAMBDA_RANGE} sustains charge; "
                                   f"tried (lambda, SOC drift): {_format(evaluated)}")
        fb = drift(b)
        if abs(fb) < tolerance:
            return done(b, fb)
        if (fa < 0.0) != (fb < 0.0):
            break
        a, fa = b, fb
    # Brent's method on the bracket [a, b], stopped as soon as the drift is within tolerance
    found: list[tuple[float, float]] = []

    def drift_or_stop(lam: float) -> float:
        value = drift(lam)
        if abs(value) < tolerance:
            found.append((lam, value))
            raise _Converged
        return value

    from scipy.optimize import brentq  # here, not at import: a fifth of a second a process need not spend

    try:
        brentq(drift_or_stop, a, b, xtol=1e-9, maxiter=max_simulations)
    except _Converged:
        return done(*found[0])
    raise CalibrationError(f"{cycle.name}: SOC drift jumps across zero at lambda ~ {a:.6g}..{b:.6g} without "
                           f"reaching {tolerance}; tried (lambda, SOC drift): {_format(evaluated)}")


class _Converged(Exception):
    pass


def _format(evaluated) -> str:
    return ", ".join(f"({lam:.4g}, {value:+.4f})" for lam, value in evaluated)


def lambda_option(text: str, words: tuple[str, ...] = ("auto",)) -> float | str:
    """The ``--lambda`` option: one of ``words`` (``auto``: calibrate) or a positive number."""
    if text in words:
        return text
    try:
        value = float(text)
    except ValueError:
        choices = " or ".join([", ".join(f"'{w}'" for w in words), "a positive number"])
        raise ValueError(f"--lambda takes {choices}, got '{text}'") from None
    if not value > 0:
        raise ValueError(f"--lambda must be positive, got {value}")
    return value
