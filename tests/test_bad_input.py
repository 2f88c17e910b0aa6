"""Bad input through the command line, in-process: every malformed cycle file, vehicle file and
argument ends with one line ``error: ...`` on stderr naming the problem, exit status 2, no
traceback, and no output file (not even a partial or temporary one).

Each case is (id, files to write, argv, words the message must contain). In files and argv,
``{d}`` is the case's temporary directory. Every ``run`` also asks for ``--json {d}/out.json``.
"""

import re
from importlib import resources

import pytest

from hybrid_hev.cli import main

VEHICLE = resources.files("hybrid_hev.data").joinpath("default_vehicle.toml").read_text(encoding="utf-8")
OUT = "{d}/out.json"


def vehicle_with(key: str, value: str) -> str:
    """The bundled vehicle file with the (unique) ``key = ...`` line set to ``value``."""
    text, n = re.subn(rf"^{key} = [^#\n]*", f"{key} = {value} ", VEHICLE, flags=re.MULTILINE)
    assert n == 1, key
    return text


def cycle_case(name, text, *words):
    return (name, {"c.csv": text}, ["run", "{d}/c.csv", "--json", OUT], words)


def vehicle_case(name, text, *words):
    return (name, {"v.toml": text}, ["run", "eudc", "--vehicle", "{d}/v.toml", "--json", OUT], words)


def args_case(name, argv, *words, files=None):
    return (name, files or {}, argv, words)


CASES = [
    # --- cycle files ---------------------------------------------------------------------------
    cycle_case("cycle-empty-file", "", "c.csv", "no header line"),
    cycle_case("cycle-header-only", "time_s,speed_kmh\n", "found 0 data rows"),
    cycle_case("cycle-one-row", "time_s,speed_kmh\n0,0\n", "found 1 data rows"),
    cycle_case("cycle-semicolons", "time_s;speed_kmh\n0;0\n1;1\n", "line 1", "delimiter must be a comma"),
    cycle_case("cycle-tabs", "time_s\tspeed_kmh\n0\t0\n1\t1\n", "delimiter must be a comma"),
    cycle_case("cycle-nan", "time_s,speed_kmh\n0,0\n1,nan\n", "line 3", "'nan' is not finite"),
    cycle_case("cycle-infinite-time", "time_s,speed_kmh\n0,0\ninf,1\n", "'inf' is not finite"),
    cycle_case("cycle-negative-speed", "time_s,speed_kmh\n0,0\n1,-3\n", "-3.0 is negative"),
    cycle_case("cycle-absurd-speed", "time_s,speed_kmh\n0,0\n100,900\n", "above 300 km/h"),
    cycle_case("cycle-absurd-acceleration", "time_s,speed_kmh\n0,0\n1,100\n", "exceeds 10 m/s^2"),
    cycle_case("cycle-duplicate-time", "time_s,speed_kmh\n0,0\n5,10\n5,12\n", "line 4",
               "time 5.0 s is not after the previous 5.0 s"),
    cycle_case("cycle-decreasing-time", "time_s,speed_kmh\n0,0\n5,10\n3,12\n", "not after the previous"),
    cycle_case("cycle-negative-start", "time_s,speed_kmh\n-2,0\n1,0\n", "first time -2.0 s is negative"),
    cycle_case("cycle-unknown-column", "time_s,speed_kmh,temp_c\n0,0,20\n1,1,20\n", "unknown column 'temp_c'"),
    cycle_case("cycle-no-speed-column", "time_s,grade\n0,0\n1,0\n", "no speed column"),
    cycle_case("cycle-two-speed-columns", "time_s,speed_kmh,speed_mps\n0,0,0\n1,1,1\n", "2 speed columns"),
    cycle_case("cycle-not-a-number", "time_s,speed_kmh\n0,0\n1,fast\n", "'fast' is not a number"),
    cycle_case("cycle-ragged-row", "time_s,speed_kmh\n0,0\n1,1,1\n", "expected 2 cells"),
    cycle_case("cycle-steep-grade", "time_s,speed_kmh,grade\n0,0,0\n1,0,0.9\n", "grade 0.9 exceeds 0.5"),
    ("cycle-not-utf8", {"c.csv": b"time_s,speed_kmh\n0,0\n1,\xff\xfe\n"}, ["run", "{d}/c.csv", "--json", OUT],
     ("not UTF-8",)),
    args_case("cycle-file-missing", ["run", "{d}/absent.csv", "--json", OUT], "absent.csv", "file not found"),
    args_case("cycle-unknown-name", ["run", "ftp57", "--json", OUT], "unknown cycle 'ftp57'",
              "did you mean 'ftp75'?"),
    args_case("cycle-unknown-name-far", ["run", "wltp", "--json", OUT], "unknown cycle 'wltp'",
              "bundled cycles: eudc, ftp75"),
    # --- vehicle files -------------------------------------------------------------------------
    vehicle_case("vehicle-empty-file", "", "section [vehicle] is missing"),
    vehicle_case("vehicle-invalid-toml", VEHICLE.replace("mass_kg = 1500.0", "mass_kg = = 1500.0"),
                 "not valid TOML"),
    vehicle_case("vehicle-unknown-key", VEHICLE.replace("[vehicle]\n", "[vehicle]\ncolour = 1.0\n"),
                 "vehicle", "colour"),
    vehicle_case("vehicle-unknown-section", VEHICLE + "\n[trailer]\nmass_kg = 300.0\n", "unknown section [trailer]"),
    vehicle_case("vehicle-missing-key", re.sub(r"^mass_kg = .*\n", "", VEHICLE, flags=re.MULTILINE),
                 "vehicle.mass_kg", "missing"),
    vehicle_case("vehicle-string-for-number", vehicle_with("mass_kg", '"heavy"'), "vehicle.mass_kg", "number"),
    vehicle_case("vehicle-negative-mass", vehicle_with("mass_kg", "-1500.0"), "vehicle.mass_kg", "-1500"),
    vehicle_case("vehicle-nan", vehicle_with("mass_kg", "nan"), "vehicle.mass_kg", "finite"),
    vehicle_case("vehicle-absurd-soc", vehicle_with("initial_soc", "1.5"), "battery.initial_soc"),
    vehicle_case("vehicle-inverted-soc-thresholds", vehicle_with("soc_low", "0.6"), "supervisor.soc_low",
                 "below supervisor.soc_high"),
    vehicle_case("vehicle-short-list", vehicle_with("ratios", "[3.54, 2.05, 1.38, 1.03]"), "gearbox.ratios", "5"),
    vehicle_case("vehicle-not-decreasing-ratios", vehicle_with("ratios", "[3.54, 2.05, 2.5, 1.03, 0.82]"),
                 "gearbox.ratios", "decrease"),
    args_case("vehicle-file-missing", ["run", "eudc", "--vehicle", "{d}/absent.toml", "--json", OUT],
              "absent.toml", "vehicle file not found"),
    # --- arguments -----------------------------------------------------------------------------
    args_case("arg-unknown-strategy", ["run", "eudc", "--strategy", "diesel", "--json", OUT],
              "--strategy", "invalid choice: 'diesel'"),
    args_case("arg-unknown-backend", ["run", "eudc", "--backend", "rk4", "--json", OUT], "--backend", "'rk4'"),
    args_case("arg-unknown-option", ["run", "eudc", "--fast", "--json", OUT], "unrecognized arguments: --fast"),
    args_case("arg-missing-cycle", ["run", "--json", OUT], "the following arguments are required: cycle"),
    args_case("arg-rtol-not-a-number", ["run", "eudc", "--rtol", "tight", "--json", OUT], "--rtol", "'tight'"),
    args_case("arg-rtol-negative", ["run", "eudc", "--rtol=-1e-5", "--json", OUT], "--rtol must be positive"),
    args_case("arg-lambda-word", ["run", "eudc", "--lambda", "sometimes", "--json", OUT],
              "--lambda takes 'auto' or a positive number, got 'sometimes'"),
    args_case("arg-lambda-negative", ["run", "eudc", "--lambda=-2", "--json", OUT], "--lambda must be positive"),
    args_case("arg-repeat-zero", ["run", "eudc", "--repeat", "0", "--json", OUT],
              "--repeat must be at least 1, got 0"),
    args_case("arg-repeat-a-moving-end", ["run", "{d}/c.csv", "--repeat", "2", "--json", OUT],
              "cannot be repeated back to back: it ends at 20 km/h", files={"c.csv": "time_s,speed_kmh\n0,0\n10,20\n"}),
    args_case("arg-output-step-zero", ["run", "eudc", "--output-step", "0", "--json", OUT],
              "--output-step must be positive"),
    args_case("arg-events-shown-negative", ["run", "eudc", "--events-shown=-3", "--json", OUT],
              "--events-shown must not be negative"),
    args_case("arg-min-coverage-above-100", ["coverage", "eudc", "--min-edge-coverage", "150", "--json", OUT],
              "--min-edge-coverage must be within 0 and 100"),
    args_case("arg-no-command", [], "the following arguments are required: command"),
    # --- output paths ----------------------------------------------------------------------------
    args_case("out-directory-missing", ["run", "eudc", "--json", "{d}/no/such/dir/out.json"],
              "directory {d}/no/such/dir does not exist"),
    args_case("out-is-a-directory", ["run", "eudc", "--json", "{d}"], "is a directory"),
    args_case("out-below-a-file", ["run", "eudc", "--events", "{d}/c.csv/events.csv", "--json", OUT],
              "{d}/c.csv is a file, not a directory", files={"c.csv": "time_s,speed_kmh\n0,0\n10,20\n"}),
    args_case("out-trace-directory-missing", ["run", "eudc", "--trace", "{d}/none/t.npz", "--json", OUT],
              "directory {d}/none does not exist"),
    args_case("out-dot-directory-missing", ["modes", "--dot", "{d}/none/g.dot"], "directory {d}/none does not exist"),
    # --- a run that starts and fails ---------------------------------------------------------------
    args_case("run-battery-depleted", ["run", "eudc", "--strategy", "electric", "--json", OUT,
                                       "--trace", "{d}/trace.csv"], "battery is depleted", "electric"),
]


def call(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exit_:  # argparse ends a usage error with SystemExit
        return exit_.code


@pytest.mark.parametrize("files, argv, words", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_gives_one_error_line_and_status_2(tmp_path, capsys, files, argv, words):
    d = str(tmp_path)
    for name, content in files.items():
        path = tmp_path / name
        path.write_bytes(content) if isinstance(content, bytes) else path.write_text(content)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    status = call([a.format(d=d) for a in argv])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("error: ")
    assert "Traceback" not in captured.err
    for word in words:
        assert word.format(d=d) in lines[0]
    # no output, partial or temporary, was left behind
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_the_table_has_at_least_30_cases_and_unique_ids():
    ids = [c[0] for c in CASES]
    assert len(ids) >= 30
    assert len(set(ids)) == len(ids)


def test_a_good_run_writes_its_output(tmp_path, capsys):
    """The baseline of the table: the same options with valid input do write the file."""
    out = tmp_path / "out.json"
    assert call(["run", "eudc", "--lambda", "2.6", "--quiet", "--json", str(out)]) == 0
    assert out.is_file() and capsys.readouterr().err == ""
