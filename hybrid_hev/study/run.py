"""One run of a study: its inputs, the hash that keys it in the store, and its execution.

A run's key is the SHA-256 of its inputs (the cycle's samples, the strategy, the whole vehicle with
the run's parameter values, the lambda option, the simulation options) and the model version (the
package version and a hash of the model's source), so a stored record is reused only for the same
computation.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

from ..drive_cycle import DriveCycle
from ..parameters import VehicleParameters
from ..simulate import SimulationOptions
from .grid import Point
from .metrics import run_metrics

__all__ = ["RunSpec", "execute", "model_version"]


@functools.cache
def model_version() -> str:
    """The version of the model: the package version and a hash of the model's source and data files
    (everything in hybrid_hev but the study package, the modes, the bundled vehicle), so that a
    changed model never reuses a stored run."""
    import hybrid_hev
    import hybrid_hev.modes

    package = Path(hybrid_hev.__file__).parent
    modes = Path(hybrid_hev.modes.__file__).parent
    files = {f"hybrid_hev/{f.relative_to(package)}": f for f in package.rglob("*.py")
             if f.relative_to(package).parts[0] not in ("study", "modes", "cycles")}
    files.update({f"modes/{f.relative_to(modes)}": f for f in modes.rglob("*.py")})
    files.update({f"data/{f.name}": f for f in (package / "data").glob("*.toml")})
    digest = hashlib.sha256()
    for name in sorted(files):   # by name inside the package, so that every installation agrees
        digest.update(name.encode() + b"\0" + files[name].read_bytes())
    return f"{hybrid_hev.__version__}+{digest.hexdigest()[:12]}"


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs; picklable, so that it can be sent to a worker process."""

    cycle: DriveCycle
    strategy: str
    point: Point
    vehicle: VehicleParameters                 # before the point's values are applied
    ecms_lambda: float | str = "auto"
    options: SimulationOptions = SimulationOptions()

    def inputs(self) -> dict:
        """The inputs as recorded: cycle, strategy, parameter values, lambda option, vehicle file."""
        return {"cycle": self.cycle.name, "strategy": self.strategy, "parameters": dict(self.point),
                "ecms_lambda": self.ecms_lambda, "vehicle": self.vehicle.source}

    @functools.cached_property
    def key(self) -> str:
        """SHA-256 of the inputs and the model version (hex)."""
        vehicle = dataclasses.asdict(self.vehicle)
        vehicle.pop("source")
        digest = hashlib.sha256()
        digest.update(json.dumps({"model_version": model_version(), "cycle": self.cycle.name,
                                  "strategy": self.strategy, "parameters": self.point, "vehicle": vehicle,
                                  "ecms_lambda": self.ecms_lambda, "options": dataclasses.asdict(self.options)},
                                 sort_keys=True).encode())
        for samples in (self.cycle.time_s, self.cycle.speed_mps, self.cycle.grade_rad):
            digest.update(samples.tobytes())
        return digest.hexdigest()


def execute(spec: RunSpec) -> dict:
    """Run ``spec``; the record holds its key, inputs, metrics (or the error) and wall time [s].

    A configuration that fails (an impossible parameter value, a run that cannot continue) gives a
    record with its error instead of raising, so that the rest of a sweep goes on.
    """
    from .. import simulate

    record = {"key": spec.key, "model_version": model_version(), "inputs": spec.inputs(), "metrics": None,
              "error": None}
    t0 = time.perf_counter()
    try:
        vehicle = spec.vehicle.replace(**dict(spec.point))
        result = simulate(spec.cycle, vehicle, strategy=spec.strategy, options=spec.options,
                          ecms_lambda=spec.ecms_lambda)
        record["metrics"] = run_metrics(result)
    except Exception as err:  # any failure of one configuration is recorded, not raised
        record["error"] = f"{type(err).__name__}: {err}"
    record["wall_time_s"] = time.perf_counter() - t0
    return record
