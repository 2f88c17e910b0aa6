"""Command line: ``hybrid-hev run``, ``compare``, ``cycles``, ``modes``, ``coverage`` and ``sweep``.

Bad input ends with one line ``error: ...`` on stderr and exit status 2 (a traceback only with
``--debug``); output files are checked before the run and written atomically. A failed check
(``modes --check``, ``coverage --min-edge-coverage``) ends with exit status 1.
"""

from __future__ import annotations

import argparse
import os
import sys

from rich.console import Console

from . import __version__
from .calibration import lambda_option
from .drive_cycle import CycleError, bundled_cycles, load_cycle
from .export import check_directory, check_writable, events_csv, write_text_atomic, write_trace
from .parameters import ParameterError, load_vehicle
from .plots import MissingExtraError
from .simulate import SimulationError, SimulationOptions
from .study.command import add_arguments as sweep_arguments, run as sweep_command
from .supervisor import STRATEGIES

EXIT_USAGE = 2
EXIT_CHECK_FAILED = 1


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every other input error
        print(f"error: {message} (see '{self.prog} --help')", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hybrid-hev", description="Parallel HEV powertrain simulator (hybrid automaton).")
    parser.add_argument("--version", action="version", version=f"hybrid-hev {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="simulate one drive cycle")
    run.add_argument("cycle", help=f"bundled cycle ({', '.join(bundled_cycles())}) or path to a CSV file")
    run.add_argument("--strategy", choices=STRATEGIES, default="hybrid", help="supervisor strategy (default: hybrid)")
    run.add_argument("--vehicle", metavar="FILE", help="vehicle parameters (TOML); default: the bundled vehicle")
    run.add_argument("--json", metavar="FILE", help="write the result summary as JSON")
    run.add_argument("--events", metavar="FILE", help="write the event log as CSV")
    run.add_argument("--trace", metavar="FILE", help="write the trace as CSV (or .npz)")
    run.add_argument("--backend", choices=("fast", "reference"), default="fast",
                     help="integrator: compiled Rosenbrock-W (fast) or scipy solve_ivp LSODA (reference)")
    run.add_argument("--rtol", type=float, default=SimulationOptions.rtol, help="relative tolerance")
    run.add_argument("--repeat", type=int, default=1, metavar="N", help="drive the cycle N times back to back")
    run.add_argument("--output-step", type=float, default=SimulationOptions.output_step_s, metavar="S",
                     help="trace sampling interval [s] (default: %(default)s); a longer one keeps long runs small")
    run.add_argument("--lambda", dest="ecms_lambda", default="auto", metavar="auto|VALUE",
                     help="ECMS equivalence factor of the hybrid: 'auto' calibrates it for charge sustenance "
                          "on this cycle (default), a number fixes it")
    run.add_argument("--events-shown", default="12", metavar="N|all", help="events listed in the report (default: 12)")
    run.add_argument("--plot", metavar="DIR", help="write the figures (PNG) into DIR; needs the 'plot' extra")
    run.add_argument("--plain", action="store_true", help="no colour, no escape codes, no progress bar")
    run.add_argument("--quiet", action="store_true", help="print nothing on success, no progress bar")
    run.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)

    cmp = sub.add_parser("compare", help="ICE car against hybrid, in the layout of the thesis's chapter 3")
    cmp.add_argument("cycles", nargs="+", metavar="CYCLE", help="bundled cycles or CSV paths")
    cmp.add_argument("--vehicle", metavar="FILE", help="vehicle parameters (TOML); default: the bundled vehicle")
    cmp.add_argument("--json", metavar="FILE", help="write every result and the thesis's figures as JSON")
    cmp.add_argument("--plot", metavar="DIR", help="write the figures, hybrid (a) over ICE (b), into DIR")
    cmp.add_argument("--plain", action="store_true", help="no colour, no escape codes, no progress bar")
    cmp.add_argument("--quiet", action="store_true", help="print nothing on success, no progress bar")
    cmp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)

    cyc = sub.add_parser("cycles", help="list the bundled drive cycles")
    cyc.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)

    modes = sub.add_parser("modes", help="show the automaton's locations and edges")
    modes.add_argument("--strategy", choices=STRATEGIES, default="hybrid", help="supervisor strategy (default: hybrid)")
    modes.add_argument("--dot", metavar="FILE", help="write the graph in Graphviz DOT")
    modes.add_argument("--graphml", metavar="FILE", help="write the graph as GraphML")
    modes.add_argument("--check", action="store_true", help="check reachability, exits, determinism, Table 2.3")
    modes.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)

    cov = sub.add_parser("coverage", help="locations and edges the drive cycles reach")
    cov.add_argument("cycles", nargs="+", metavar="CYCLE", help="bundled cycle or path to a CSV file")
    cov.add_argument("--strategy", choices=STRATEGIES, default="hybrid", help="supervisor strategy (default: hybrid)")
    cov.add_argument("--min-edge-coverage", type=float, default=0.0, metavar="PCT",
                     help="exit with status 1 below this edge coverage [%%]")
    cov.add_argument("--json", metavar="FILE", help="write the coverage as JSON")
    cov.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)

    sweep = sub.add_parser("sweep", help="clutch studies: parameter grids over cycles and strategies, in parallel")
    sweep_arguments(sweep)
    sweep.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    return parser


def _console(args) -> Console:
    """stdout, without colour or escape codes with --plain or NO_COLOR (and when not a terminal)."""
    plain = args.plain or bool(os.environ.get("NO_COLOR"))
    return Console(color_system=None) if plain else Console()


def _check_plot(directory: str | None) -> None:
    if directory:
        from .plots import require_matplotlib

        require_matplotlib()
        check_directory(directory)


def _run(args) -> int:
    import hybrid_hev as hh
    from .progress import RunProgress
    from .report import print_summary

    if args.repeat < 1:
        raise ValueError(f"--repeat must be at least 1, got {args.repeat}")
    cycle = load_cycle(args.cycle).repeated(args.repeat)
    vehicle = load_vehicle(args.vehicle)
    for path in (args.json, args.events, args.trace):
        if path:
            check_writable(path)
    _check_plot(args.plot)
    if not args.rtol > 0:
        raise ValueError(f"--rtol must be positive, got {args.rtol}")
    if not args.output_step > 0:
        raise ValueError(f"--output-step must be positive, got {args.output_step}")
    ecms_lambda = lambda_option(args.ecms_lambda)
    events_shown = _events_shown_option(args.events_shown)
    with RunProgress(enabled=not (args.quiet or args.plain)) as progress:
        result = hh.simulate(cycle, vehicle, strategy=args.strategy, backend=args.backend, rtol=args.rtol,
                             output_step_s=args.output_step, ecms_lambda=ecms_lambda, on_progress=progress)
    if args.json:
        write_text_atomic(args.json, result.to_json() + "\n")
    if args.events:
        write_text_atomic(args.events, events_csv(result.events, vehicle.vehicle.wheel_radius_m))
    if args.trace:
        write_trace(args.trace, result.trace)
    if args.plot:
        from .plots import write_figures

        write_figures([(f"{result.cycle}, {result.strategy}", result)], args.plot,
                      prefix=f"{result.cycle}_{result.strategy}_")
    if not args.quiet:
        print_summary(result, _console(args), events_shown=events_shown, vehicle=vehicle.source)
    return 0


def _cycles(args) -> int:
    from .report import print_cycles

    print_cycles([load_cycle(name) for name in bundled_cycles()], Console())
    return 0


def _modes(args) -> int:
    from .inspect import check_automaton, edge_table, export_graph, graph_dot, graph_graphml, location_table
    from .parameters import model_parameters
    from .supervisor import build_automaton

    for path in (args.dot, args.graphml):
        if path:
            check_writable(path)
    automaton = build_automaton(args.strategy)
    params = model_parameters(load_vehicle(), args.strategy)
    console = Console()
    console.print(location_table(automaton))
    console.print(edge_table(automaton, params))
    graph = export_graph(automaton, params)
    if args.dot:
        write_text_atomic(args.dot, graph_dot(graph))
    if args.graphml:
        write_text_atomic(args.graphml, graph_graphml(graph))
    if not args.check:
        return 0
    problems = check_automaton(automaton)
    for problem in problems:
        console.print(f"check failed: {problem}", markup=False)
    if problems:
        return EXIT_CHECK_FAILED
    console.print(f"check passed: {automaton.graph.number_of_nodes()} locations, {len(automaton.edges)} edges")
    return 0


def _coverage(args) -> int:
    from .coverage import coverage, print_coverage
    from .parameters import model_parameters
    from .progress import RunProgress
    from .simulate import Simulation

    if not 0.0 <= args.min_edge_coverage <= 100.0:
        raise ValueError(f"--min-edge-coverage must be within 0 and 100, got {args.min_edge_coverage}")
    cycles = [load_cycle(name) for name in args.cycles]
    if args.json:
        check_writable(args.json)
    vehicle = load_vehicle()
    with RunProgress() as progress:
        runs = [Simulation(c, vehicle, args.strategy, on_progress=progress).run() for c in cycles]
    cov = coverage(runs, args.strategy)
    if args.json:
        write_text_atomic(args.json, cov.to_json() + "\n")
    print_coverage(cov, Console(), model_parameters(vehicle, args.strategy))
    if cov.edge_coverage_pct < args.min_edge_coverage:
        print(f"edge coverage {cov.edge_coverage_pct:.1f} % is below the minimum {args.min_edge_coverage:g} %",
              file=sys.stderr)
        return EXIT_CHECK_FAILED
    return 0


def _events_shown_option(text: str) -> int | None:
    """--events-shown: a count, or ``all`` (None)."""
    if text == "all":
        return None
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"--events-shown takes 'all' or a whole number, got '{text}'") from None
    if value < 0:
        raise ValueError(f"--events-shown must not be negative, got {value}")
    return value


def _compare(args) -> int:
    import json

    from .comparison import STRATEGY_PAIR, compare, print_comparison
    from .progress import RunProgress

    cycles = [load_cycle(c) for c in args.cycles]
    vehicle = load_vehicle(args.vehicle)
    if args.json:
        check_writable(args.json)
    _check_plot(args.plot)
    with RunProgress(enabled=not (args.quiet or args.plain)) as progress:
        comparison = compare(cycles, vehicle, on_progress=progress)
    if args.json:
        write_text_atomic(args.json, json.dumps(comparison.to_dict(), indent=2, default=float) + "\n")
    if args.plot:
        from .plots import write_figures

        for cycle, pair in comparison.results.items():
            panels = [(f"({letter}) {s}", pair[s]) for letter, s in zip("ab", STRATEGY_PAIR)]
            write_figures(panels, args.plot, prefix=f"{cycle}_")
    if not args.quiet:
        print_comparison(comparison, _console(args))
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return {"run": _run, "cycles": _cycles, "modes": _modes, "coverage": _coverage,
                "compare": _compare, "sweep": sweep_command}[args.command](args)
    except (CycleError, ParameterError, SimulationError, MissingExtraError, OSError, ValueError) as err:
        if args.debug:
            raise
        print(f"error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
