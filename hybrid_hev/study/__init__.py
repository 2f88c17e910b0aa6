"""Studies over many configurations: parameter grids over cycles and strategies, run on an executor
(serial, local processes, Dask), stored run by run so that an interrupted sweep resumes.

>>> from hybrid_hev.study import Sweep, run_sweep, parse_axis, cartesian_points, ProcessExecutor
>>> sweep = Sweep((hh.load_cycle("eudc"),), tuple(cartesian_points([parse_axis("supervisor.soc_low=0.25,0.3")])))
>>> with ProcessExecutor() as pool:
...     outcome = run_sweep(sweep, pool)
"""

from .executors import DaskExecutor, Executor, ExecutorError, ProcessExecutor, SerialExecutor
from .grid import Axis, cartesian_points, parse_axis, read_points
from .metrics import METRICS, run_metrics
from .run import RunSpec, execute
from .store import RunStore
from .sweep import Sweep, SweepOutcome, run_sweep

__all__ = ["Sweep", "SweepOutcome", "run_sweep", "Axis", "parse_axis", "cartesian_points", "read_points",
           "RunStore", "RunSpec", "execute", "METRICS", "run_metrics", "Executor", "ExecutorError",
           "SerialExecutor", "ProcessExecutor", "DaskExecutor"]
