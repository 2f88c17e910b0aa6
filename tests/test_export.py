"""Exports: the trace (CSV or .npz) and the event log (CSV) with units in the column names, the JSON
summary, all written atomically and checked before the run."""

import csv
import io
import json
import os
import stat

import numpy as np
import pytest

import hybrid_hev as hh
from hybrid_hev.cli import main
from hybrid_hev.export import events_csv, write_atomic, write_text_atomic, write_trace

# unit suffixes of the column names, and the columns that are dimensionless or discrete
UNITS = ("_s", "_kmh", "_mps", "_mps2", "_rad_s", "_rad", "_a", "_v", "_nm", "_n", "_w", "_j", "_kg", "_kg_s", "_m", "_pa")
UNITLESS = {"soc", "throttle", "lambda", "lambda_delay", "lambda_sensor", "z_lambda", "firing_share", "mode", "clutch", "gear", "kind", "source", "target", "label", "guard", "energy_kind"}


@pytest.fixture(scope="module")
def result():
    return hh.simulate("eudc", ecms_lambda=2.6)


def _has_unit(name):
    return name in UNITLESS or name.endswith(UNITS)


def test_trace_columns_carry_units(result):
    assert [c for c in result.trace.columns if not _has_unit(c)] == []


def test_trace_csv_round_trips(result, tmp_path):
    path = tmp_path / "trace.csv"
    write_trace(path, result.trace)
    header = path.read_text().splitlines()[0].split(",")
    assert header == result.trace.columns
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (len(result.trace), len(header))
    for k, name in enumerate(header):
        np.testing.assert_allclose(data[:, k], result.trace[name], rtol=1e-9, atol=1e-12, err_msg=name)


def test_trace_npz_round_trips_exactly(result, tmp_path):
    path = tmp_path / "trace.npz"
    write_trace(path, result.trace)
    with np.load(path) as z:
        assert list(z.files) == result.trace.columns
        for name in z.files:
            np.testing.assert_array_equal(z[name], result.trace[name])
    assert [p.name for p in tmp_path.iterdir()] == ["trace.npz"]  # no temporary left behind


def test_events_csv_has_one_row_per_event_with_units(result):
    rows = list(csv.reader(io.StringIO(events_csv(result.events, 0.30))))
    header, body = rows[0], rows[1:]
    assert [c for c in header if not _has_unit(c)] == []
    assert len(body) == len(result.events)
    assert [float(r[0]) for r in body] == pytest.approx([e.t for e in result.events], abs=1e-9)
    assert [r[1] for r in body] == [e.kind for e in result.events]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.csv"
    write_text_atomic(path, "old\n")

    def half_then_fail(tmp):
        with open(tmp, "w") as f:
            f.write("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_atomic(path, half_then_fail)
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_written_files_get_the_permissions_of_a_new_file(tmp_path):
    mask = os.umask(0o022)
    try:
        path = tmp_path / "out.json"
        write_text_atomic(path, "{}")
        assert stat.S_IMODE(path.stat().st_mode) == 0o644
    finally:
        os.umask(mask)


def test_run_writes_every_export(tmp_path, capsys):
    files = {"json": tmp_path / "r.json", "events": tmp_path / "e.csv", "trace": tmp_path / "t.npz"}
    assert main(["run", "eudc", "--lambda", "2.6", "--quiet", "--json", str(files["json"]),
                 "--events", str(files["events"]), "--trace", str(files["trace"])]) == 0
    data = json.loads(files["json"].read_text())
    assert data["cycle"] == "eudc" and data["ecms_lambda"] == 2.6
    assert len(files["events"].read_text().splitlines()) == data["events"] + 1
    with np.load(files["trace"]) as z:
        assert "speed_kmh" in z.files and "t_s" in z.files


def test_an_unwritable_export_fails_before_the_run_and_writes_nothing(tmp_path, capsys):
    good = tmp_path / "r.json"
    assert main(["run", "eudc", "--json", str(good), "--trace", str(tmp_path / "missing" / "t.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "does not exist" in err[0]
    assert list(tmp_path.iterdir()) == []
