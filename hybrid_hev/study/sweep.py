"""A sweep: every parameter point on every cycle with every strategy, run on an executor, each
finished run stored at once, stored runs reused."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..drive_cycle import DriveCycle
from ..parameters import VehicleParameters, load_vehicle
from ..simulate import SimulationOptions
from ..supervisor import STRATEGIES
from .executors import Executor, SerialExecutor
from .grid import Point
from .run import RunSpec, execute, model_version
from .store import RunStore

__all__ = ["Sweep", "SweepOutcome", "run_sweep"]


@dataclass(frozen=True)
class Sweep:
    """The runs of a study, in order: cycles, then strategies, then points (the last varies fastest)."""

    cycles: tuple[DriveCycle, ...]
    points: tuple[Point, ...] = ((),)
    strategies: tuple[str, ...] = ("hybrid",)
    vehicle: VehicleParameters = field(default_factory=load_vehicle)
    ecms_lambda: float | str = "auto"
    options: SimulationOptions = SimulationOptions()

    def __post_init__(self):
        for s in self.strategies:
            if s not in STRATEGIES:
                raise ValueError(f"unknown strategy '{s}'; choose from {', '.join(STRATEGIES)}")
        for point in self.points:
            paths = [path for path, _ in point]
            if len(set(paths)) != len(paths):
                twice = next(path for path in paths if paths.count(path) > 1)
                raise ValueError(f"{twice} is given twice for one point (in the point file and as an axis?)")
        if self.ecms_lambda != "vehicle" and any(path == "supervisor.ecms_lambda" for p in self.points
                                                 for path, _ in p):
            raise ValueError("sweeping supervisor.ecms_lambda needs the lambda option 'vehicle' "
                             "(otherwise the lambda option overrides the swept value)")

    @property
    def parameters(self) -> list[str]:
        """The parameter paths that take more than one value."""
        values: dict[str, set] = {}
        for point in self.points:
            for path, value in point:
                values.setdefault(path, set()).add(value)
        return [path for path, seen in values.items() if len(seen) > 1]

    def runs(self) -> list[RunSpec]:
        """The distinct runs (a point listed twice is run once)."""
        specs = (RunSpec(c, s, p, self.vehicle, self.ecms_lambda, self.options)
                 for c in self.cycles for s in self.strategies for p in self.points)
        return list({spec.key: spec for spec in specs}.values())


@dataclass
class SweepOutcome:
    """Every run's record in sweep order, and how many were computed now or reused from the store."""

    records: list[dict]
    parameters: list[str]
    computed: int
    reused: int
    executor: str

    @property
    def failed(self) -> int:
        return sum(r["error"] is not None for r in self.records)

    def to_dict(self) -> dict:
        return {"model_version": model_version(), "executor": self.executor, "runs": len(self.records),
                "computed": self.computed, "reused": self.reused, "failed": self.failed,
                "parameters": self.parameters, "records": self.records}


def run_sweep(sweep: Sweep, executor: Executor | None = None, store: RunStore | None = None,
              on_record: Callable[[dict, bool], None] | None = None) -> SweepOutcome:
    """Run what ``store`` does not hold yet on ``executor`` (default: serial), adding each finished
    run to ``store`` at once. ``on_record(record, reused)`` is called for every run."""
    executor = executor or SerialExecutor()
    specs = sweep.runs()
    records: dict[str, dict] = {}
    missing = []
    for spec in specs:
        stored = store.get(spec.key) if store is not None else None
        if stored is None:
            missing.append(spec)
        else:
            records[spec.key] = stored
            if on_record:
                on_record(stored, True)
    for _, record in executor.map_unordered(execute, missing):
        records[record["key"]] = record
        if store is not None:
            store.add(record)
        if on_record:
            on_record(record, False)
    return SweepOutcome([records[spec.key] for spec in specs], sweep.parameters, computed=len(missing),
                        reused=len(specs) - len(missing), executor=executor.name)
