"""``hybrid-hev sweep``: its options, and the sweep with a progress bar, summary and output files."""

from __future__ import annotations

import argparse

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from ..calibration import lambda_option
from ..drive_cycle import load_cycle
from ..export import check_writable, write_text_atomic
from ..parameters import load_vehicle
from ..supervisor import STRATEGIES
from .executors import DaskExecutor, ProcessExecutor, SerialExecutor
from .grid import cartesian_points, parse_axis, read_points
from .metrics import METRICS
from .store import RunStore
from .summary import DEFAULT_PIVOTS, print_sweep, sweep_csv, sweep_json
from .sweep import Sweep, run_sweep

__all__ = ["add_arguments", "run"]

DEFAULT_STORE = "hybrid-hev-sweep.jsonl"
EXIT_RUNS_FAILED = 1


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("cycles", nargs="+", metavar="CYCLE", help="bundled cycles or CSV paths")
    parser.add_argument("--param", action="append", default=[], metavar="PATH=VALUES",
                        help="a swept vehicle parameter: PATH=v1,v2,... or PATH=lo:hi:step, PATH as in the "
                             "vehicle TOML (clutch.hybrid.max_torque_nm); repeat for a Cartesian grid")
    parser.add_argument("--points", metavar="FILE", help="explicit points: a CSV file (header: parameter paths) "
                                                         "or a TOML file of [[point]] tables")
    parser.add_argument("--strategy", nargs="+", choices=STRATEGIES, default=["hybrid"], dest="strategies",
                        help="strategies to run (default: hybrid)")
    parser.add_argument("--vehicle", metavar="FILE", help="vehicle parameters (TOML); default: the bundled vehicle")
    parser.add_argument("--lambda", dest="ecms_lambda", default="auto", metavar="auto|vehicle|VALUE",
                        help="ECMS lambda of the hybrid: calibrated per run (auto, default), the vehicle's value "
                             "(needed to sweep supervisor.ecms_lambda), or fixed")
    parser.add_argument("--store", default=DEFAULT_STORE, metavar="FILE",
                        help=f"finished runs, reused on a rerun (JSON lines; default: {DEFAULT_STORE})")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N",
                       help="local worker processes (default: one per core; 1 runs in this process)")
    where.add_argument("--dask-scheduler", metavar="ADDRESS", help="run on the Dask cluster of this scheduler")
    where.add_argument("--dask-local", type=int, metavar="N", help="start a local Dask cluster of N workers")
    parser.add_argument("--csv", metavar="FILE", help="write one row per run as CSV")
    parser.add_argument("--json", metavar="FILE", help="write the sweep (counts and every record) as JSON")
    parser.add_argument("--pivot", action="append", choices=list(METRICS), metavar="METRIC",
                        help="metric of the pivot tables when two parameters vary (repeatable; default: "
                             f"{' and '.join(DEFAULT_PIVOTS)})")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no summary")


def _executor(args):
    if args.dask_scheduler:
        return DaskExecutor(address=args.dask_scheduler)
    if args.dask_local is not None:
        return DaskExecutor(local_workers=args.dask_local)
    if args.workers == 1:
        return SerialExecutor()
    return ProcessExecutor(args.workers)


def run(args) -> int:
    """The sweep command; exit status 1 when a configuration failed (its error is in the output)."""
    cycles = tuple(load_cycle(c) for c in args.cycles)
    vehicle = load_vehicle(args.vehicle)
    points = read_points(args.points) if args.points else [()]
    axes = cartesian_points([parse_axis(a) for a in args.param])
    points = [p + q for p in points for q in axes]
    sweep = Sweep(cycles, tuple(points), tuple(dict.fromkeys(args.strategies)), vehicle,
                  lambda_option(args.ecms_lambda, ("auto", "vehicle")))
    for path in (args.csv, args.json):
        if path:
            check_writable(path)
    n_runs = len(sweep.runs())
    with _executor(args) as executor, RunStore(args.store) as store:
        stderr = Console(stderr=True)
        progress = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[note]}"),
                            TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                            console=stderr, disable=args.quiet or not stderr.is_terminal)
        with progress:
            task = progress.add_task("sweep", total=n_runs, note="")
            counts = {"reused": 0, "failed": 0}

            def on_record(record: dict, reused: bool) -> None:
                counts["reused"] += reused
                counts["failed"] += record["error"] is not None
                progress.update(task, advance=1, note=f"{counts['reused']} reused, {counts['failed']} failed")

            outcome = run_sweep(sweep, executor, store, on_record)
    if args.csv:
        write_text_atomic(args.csv, sweep_csv(outcome))
    if args.json:
        write_text_atomic(args.json, sweep_json(outcome))
    if not args.quiet:
        print_sweep(outcome, Console(), tuple(args.pivot or DEFAULT_PIVOTS))
    return EXIT_RUNS_FAILED if outcome.failed else 0
