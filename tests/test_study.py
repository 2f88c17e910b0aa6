"""Sweeps: grids, the resumable store, identical results on every executor, interruption and resume,
failing configurations, and the `hybrid-hev sweep` command."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

import hybrid_hev as hh
from hybrid_hev.cli import main
from hybrid_hev.parameters import ParameterError
from hybrid_hev.study import (DaskExecutor, ProcessExecutor, RunStore, SerialExecutor, Sweep, cartesian_points,
                              parse_axis, read_points, run_sweep)
from hybrid_hev.study.metrics import METRICS


# --- grids --------------------------------------------------------------------------------------------

def test_an_axis_takes_a_list_or_an_inclusive_range():
    assert parse_axis("clutch.hybrid.max_torque_nm=120,160,200").values == (120.0, 160.0, 200.0)
    assert parse_axis("supervisor.soc_low=0.25:0.35:0.05").values == (0.25, 0.3, 0.35)
    assert parse_axis("supervisor.soc_low=0.25:0.36:0.05").values == (0.25, 0.3, 0.35)


@pytest.mark.parametrize("text, message", [
    ("supervisor.soc_low", "PATH=v1,v2"),
    ("supervisor.soc_low=0.3,x", "'x' is not a number"),
    ("supervisor.soc_low=0.4:0.3:0.05", "lo <= hi and step > 0"),
    ("supervisor.soc_low=0.3,0.3", "repeated"),
])
def test_a_malformed_axis_says_what_is_wrong(text, message):
    with pytest.raises(ValueError, match=message):
        parse_axis(text)


def test_a_short_parameter_name_is_refused_naming_the_real_ones():
    with pytest.raises(ParameterError) as err:
        parse_axis("clutch.max_torque=120,160")
    text = str(err.value)
    assert "'clutch.max_torque'" in text
    assert "clutch.hybrid.max_torque_nm" in text and "clutch.conventional.max_torque_nm" in text
    with pytest.raises(ParameterError, match="did you mean 'supervisor.soc_low'"):
        hh.load_vehicle().replace(**{"supervisor.soc_lo": 0.3})


def test_the_grid_is_cartesian_and_point_files_list_points(tmp_path):
    axes = [parse_axis("clutch.hybrid.max_torque_nm=150,200"), parse_axis("supervisor.soc_low=0.25,0.3")]
    points = cartesian_points(axes)
    assert len(points) == 4 and points[1] == (("clutch.hybrid.max_torque_nm", 150.0), ("supervisor.soc_low", 0.3))
    csv_file = tmp_path / "points.csv"
    csv_file.write_text("# two points\nclutch.hybrid.max_torque_nm,supervisor.soc_low\n150,0.25\n200,0.3\n")
    toml_file = tmp_path / "points.toml"
    toml_file.write_text('[[point]]\nclutch.hybrid.max_torque_nm = 150\n"supervisor.soc_low" = 0.25\n'
                         '[[point]]\nclutch.hybrid.max_torque_nm = 200\nsupervisor.soc_low = 0.3\n')
    assert read_points(csv_file) == read_points(toml_file) == [points[0], points[3]]


# --- the store ------------------------------------------------------------------------------------------

def test_the_store_skips_a_torn_last_line_and_appends_on_a_fresh_line(tmp_path):
    path = tmp_path / "store.jsonl"
    path.write_text(json.dumps({"key": "a", "metrics": {"x": 1}}) + "\n" + '{"key": "b", "metr')
    with RunStore(path) as store:
        assert "a" in store and "b" not in store and store.torn_lines == 1
        store.add({"key": "c", "metrics": {"x": 3}})
    with RunStore(path) as store:
        assert len(store) == 2 and store.get("c")["metrics"] == {"x": 3} and store.torn_lines == 1


# --- executors and resume -------------------------------------------------------------------------------

def _comparable(outcome):
    """What must not depend on the executor: keys, inputs, metrics, errors (not the wall time)."""
    return [(r["key"], r["inputs"], r["metrics"], r["error"]) for r in outcome.records]


def test_serial_process_pool_and_dask_give_identical_results():
    # eudc with a fixed lambda: a short sweep whose clutch sizes change the couplings
    points = tuple(cartesian_points([parse_axis("clutch.hybrid.max_torque_nm=150,200")]))
    sweep = Sweep((hh.load_cycle("eudc"),), points, ("hybrid", "ice"), ecms_lambda=2.6)
    serial = run_sweep(sweep, SerialExecutor())
    with ProcessExecutor(2) as pool:
        pooled = run_sweep(sweep, pool)
    with DaskExecutor(local_workers=2) as dask:
        distributed = run_sweep(sweep, dask)
    assert _comparable(serial) == _comparable(pooled) == _comparable(distributed)
    assert (serial.executor, pooled.executor, distributed.executor) == ("serial", "processes", "dask")
    hybrid = [r["metrics"] for r in serial.records if r["inputs"]["strategy"] == "hybrid"]
    assert len(hybrid) == 2 and hybrid[0]["clutch_dissipated_energy_j"] != hybrid[1]["clutch_dissipated_energy_j"]
    assert set(hybrid[0]) == set(METRICS) and hybrid[0]["ecms_lambda"] == 2.6


def test_a_failing_configuration_records_its_error_and_the_sweep_goes_on(tmp_path):
    sweep = Sweep((hh.load_cycle("eudc"),), tuple(cartesian_points([parse_axis("supervisor.soc_low=0.3,0.6")])),
                  ("hybrid",), ecms_lambda=2.6)
    with RunStore(tmp_path / "store.jsonl") as store:
        outcome = run_sweep(sweep, SerialExecutor(), store)
    ok, bad = outcome.records
    assert ok["error"] is None and ok["metrics"]["clutch_couplings"] > 0
    assert bad["metrics"] is None and "soc_low (0.6) must be below supervisor.soc_high" in bad["error"]
    assert outcome.failed == 1 and outcome.computed == 2
    with RunStore(tmp_path / "store.jsonl") as store:   # the error is a finished run too: not recomputed
        again = run_sweep(sweep, SerialExecutor(), store)
    assert again.computed == 0 and again.reused == 2 and again.records == outcome.records


def _cli(*args):
    # -P: the working directory is not put on sys.path, so the installed package is imported and not
    # the source tree (whose modes/ and cycles/ are mapped into the package only by the installer)
    return [sys.executable, "-P", "-m", "hybrid_hev.cli", "sweep", *args]


def _finished_lines(path):
    if not path.exists():
        return []
    return [line for line in path.read_text().splitlines() if line.endswith("}")]


def test_a_killed_sweep_resumes_computing_only_the_missing_runs(tmp_path):
    store = tmp_path / "store.jsonl"
    args = ["ftp75", "--strategy", "ice", "--param", "clutch.conventional.max_torque_nm=300:550:50",
            "--store", str(store), "--workers", "1", "--quiet"]
    n = 6
    proc = subprocess.Popen(_cli(*args), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not _finished_lines(store) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, f"the sweep ended before it could be killed: {proc.stderr.read()}"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    finished = len(_finished_lines(store))
    assert 1 <= finished < n, f"the sweep was killed after {finished} of {n} runs"
    out = tmp_path / "sweep.json"
    assert main(["sweep", *args, "--json", str(out)]) == 0     # the rerun, in this process
    result = json.loads(out.read_text())
    assert (result["runs"], result["reused"], result["computed"]) == (n, finished, n - finished)
    keys = [json.loads(line)["key"] for line in _finished_lines(store)]
    assert len(keys) == len(set(keys)) == n          # every run stored once: none computed twice
    assert {r["key"] for r in result["records"]} == set(keys)


# --- the command ----------------------------------------------------------------------------------------

def test_sweep_command_writes_csv_and_json_and_prints_a_pivot(tmp_path, capsys):
    csv_out, json_out = tmp_path / "s.csv", tmp_path / "s.json"
    code = main(["sweep", "eudc", "--param", "clutch.hybrid.max_torque_nm=150,200", "--param",
                 "supervisor.soc_low=0.3,0.6", "--lambda", "2.6", "--workers", "1", "--store",
                 str(tmp_path / "store.jsonl"), "--csv", str(csv_out), "--json", str(json_out)])
    assert code == 1                                   # soc_low 0.6 is above soc_high: two runs failed
    text = capsys.readouterr().out
    assert "clutch_couplings [-] · eudc · hybrid" in text and "clutch.hybrid.max_torque_nm \\ supervisor.soc_low" in text
    data = json.loads(json_out.read_text())
    assert (data["runs"], data["computed"], data["failed"]) == (4, 4, 2)
    rows = csv_out.read_text().splitlines()
    assert len(rows) == 5 and "clutch.hybrid.max_torque_nm" in rows[0] and "energy_per_coupling_j" in rows[0]


def test_sweep_with_a_bad_parameter_is_a_one_line_error_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["sweep", "eudc", "--param", "clutch.max_torque=120,160", "--store", str(tmp_path / "st.jsonl"),
                 "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: unknown parameter 'clutch.max_torque'")
    assert "clutch.hybrid.max_torque_nm" in err[0]
    assert not out.exists() and not (tmp_path / "st.jsonl").exists()


def test_the_dask_executor_without_dask_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)   # as if the extra were not installed
    assert main(["sweep", "eudc", "--dask-local", "1", "--store", str(tmp_path / "st.jsonl")]) == 2
    assert 'pip install "hybrid_hev[dask]"' in capsys.readouterr().err


def test_a_dead_pool_worker_is_an_executor_error_not_a_hang():
    from hybrid_hev.study import ExecutorError

    with ProcessExecutor(1) as pool, pytest.raises(ExecutorError, match="worker process died"):
        list(pool.map_unordered(os._exit, [3]))        # the worker process ends itself


_POOL_SCRIPT = """
import sys, time
from hybrid_hev.study import ProcessExecutor

def long_run(started):
    open(started, "w").close()
    time.sleep(60)

if __name__ == "__main__":
    try:
        with ProcessExecutor(2) as pool:
            for _ in pool.map_unordered(long_run, sys.argv[1:]):
                pass
    except KeyboardInterrupt:          # as the command line does: a message, then a normal exit
        print("interrupted", file=sys.stderr)
"""


def _pool_in_long_runs(tmp_path):
    """A process running a sweep of two 60 s runs on a 2-process pool, once both runs have started;
    and its two workers."""
    import psutil

    script = tmp_path / "pool.py"
    script.write_text(_POOL_SCRIPT)
    started = [tmp_path / f"started-{i}" for i in range(2)]
    proc = subprocess.Popen([sys.executable, str(script), *map(str, started)], start_new_session=True,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not all(f.exists() for f in started):
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.05)
    workers = [p for p in psutil.Process(proc.pid).children() if "resource_tracker" not in " ".join(p.cmdline())]
    assert len(workers) == 2
    return proc, workers


def test_pool_workers_end_when_the_sweep_process_is_killed(tmp_path):
    import psutil

    proc, workers = _pool_in_long_runs(tmp_path)
    proc.kill()
    proc.wait()
    _, alive = psutil.wait_procs(workers, timeout=20)
    assert not alive, "pool workers outlived the process that started them"


def test_ctrl_c_stops_a_process_pool_sweep_at_once(tmp_path):
    import psutil

    proc, workers = _pool_in_long_runs(tmp_path)
    os.killpg(proc.pid, signal.SIGINT)                 # Ctrl-C: SIGINT to the whole process group
    proc.wait(timeout=20)                              # well before the runs would end
    assert proc.stderr.read().strip().endswith(b"interrupted")
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive


def test_a_stored_run_of_another_model_version_is_computed_again(tmp_path, monkeypatch):
    import hybrid_hev.study.run as run

    sweep = Sweep((hh.load_cycle("eudc"),), strategies=("ice",))
    with RunStore(tmp_path / "store.jsonl") as store:
        first = run_sweep(sweep, SerialExecutor(), store)
        monkeypatch.setattr(run, "model_version", lambda: "0.1.0+another-model")
        changed = run_sweep(Sweep((hh.load_cycle("eudc"),), strategies=("ice",)), SerialExecutor(), store)
    assert (first.computed, changed.computed, changed.reused) == (1, 1, 0)
    assert changed.records[0]["key"] != first.records[0]["key"]
    assert changed.records[0]["model_version"] == "0.1.0+another-model"
