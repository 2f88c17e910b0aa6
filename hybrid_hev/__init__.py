"""hybrid_hev: a parallel hybrid electric vehicle powertrain as a discrete-event hybrid automaton.

>>> import hybrid_hev as hh
>>> result = hh.simulate("eudc", strategy="hybrid")
>>> result.fuel_l_per_100km, result.clutch_couplings, result.clutch_dissipated_energy_j
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Callable
from pathlib import Path

from . import compile_cache

compile_cache.install()  # before any compiled function of the package is defined

from .calibration import CalibrationError, LambdaCalibration, calibrate_lambda
from .drive_cycle import CycleError, DriveCycle, bundled_cycles, load_cycle
from .events import ClutchCoupling, Event, EventLog
from .parameters import ParameterError, VehicleParameters, load_vehicle
from .result import Result
from .simulate import ChatteringError, Simulation, SimulationError, SimulationOptions
from .supervisor import STRATEGIES, build_automaton
from .trace import Trace

__version__ = "0.1.0"

__all__ = ["simulate", "calibrate_lambda", "LambdaCalibration", "CalibrationError", "load_cycle", "load_vehicle", "bundled_cycles", "build_automaton", "DriveCycle",
           "VehicleParameters", "SimulationOptions", "Simulation", "Result", "Trace", "EventLog", "Event",
           "ClutchCoupling", "CycleError", "ParameterError", "SimulationError", "ChatteringError", "STRATEGIES"]


def simulate(cycle: DriveCycle | str | Path, vehicle: VehicleParameters | str | Path | None = None,
             strategy: str = "hybrid", options: SimulationOptions | None = None,
             ecms_lambda: float | str = "auto",
             on_progress: Callable[[Simulation], None] | None = None, **option_values) -> Result:
    """Simulate ``vehicle`` (default: the bundled one) over ``cycle`` (bundled name, CSV path or
    DriveCycle) with strategy ``hybrid``, ``ice`` or ``electric``.

    ``ecms_lambda`` (hybrid only): ``"auto"`` calibrates the ECMS equivalence factor for charge
    sustenance on this cycle (cached), a number fixes it, ``"vehicle"`` takes the vehicle file's value.
    ``on_progress(simulation)`` is called as every simulation advances, the calibration's included.
    Other keyword arguments set :class:`SimulationOptions` fields (e.g. ``backend="reference"``)."""
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy '{strategy}'; choose one of {', '.join(STRATEGIES)}")
    if not isinstance(cycle, DriveCycle):
        cycle = load_cycle(cycle)
    if not isinstance(vehicle, VehicleParameters):
        vehicle = load_vehicle(vehicle)
    if options is None:
        options = SimulationOptions(**_checked_options(option_values))
    elif option_values:
        raise TypeError("give either options or option keyword arguments, not both")
    calibration = None
    if strategy == "hybrid":
        if ecms_lambda == "auto":
            calibration = calibrate_lambda(vehicle, cycle, options=options, on_progress=on_progress)
            vehicle = vehicle.replace(**{"supervisor.ecms_lambda": calibration.ecms_lambda})
        elif ecms_lambda != "vehicle":
            if isinstance(ecms_lambda, str) or not ecms_lambda > 0:
                raise ValueError(f"ecms_lambda must be 'auto', 'vehicle' or a positive number, got {ecms_lambda!r}")
            vehicle = vehicle.replace(**{"supervisor.ecms_lambda": float(ecms_lambda)})
    result = Result.from_simulation(Simulation(cycle, vehicle, strategy, options, on_progress).run())
    result.ecms_lambda = vehicle.supervisor.ecms_lambda if strategy == "hybrid" else None
    result.lambda_calibration_runs = calibration.simulations if calibration is not None else 0
    return result


def _checked_options(option_values: dict) -> dict:
    """``option_values`` if every key names a :class:`SimulationOptions` field; else a TypeError that
    names the unknown key, the closest known name and the fields."""
    fields = [f.name for f in dataclasses.fields(SimulationOptions)]
    for key in option_values:
        if key not in fields:
            close = difflib.get_close_matches(key, fields + ["ecms_lambda", "strategy", "options"], n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise TypeError(f"simulate() got an unknown option '{key}'{hint}; options are {', '.join(fields)}")
    return option_values
