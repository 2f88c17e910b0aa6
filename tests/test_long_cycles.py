"""Long cycles: cycles repeated back to back, the trace's row store, and 10 x FTP-75 (5 simulated
hours) with a decimated trace. Peak memory against length is measured by benchmarks/bench_memory.py."""

import numpy as np
import pytest

import hybrid_hev as hh
from hybrid_hev.drive_cycle import CycleError, DriveCycle
from hybrid_hev.trace import TraceRows

ECMS_LAMBDA = 2.6   # fixed: one simulation per run


def test_repeated_cycle_is_the_cycle_back_to_back():
    ftp = hh.load_cycle("ftp75")
    three = ftp.repeated(3)
    step = ftp.time_s[1] - ftp.time_s[0]
    assert three.name == "ftp75_x3"
    assert three.time_s.size == 3 * ftp.time_s.size
    assert np.all(np.diff(three.time_s) > 0.0)
    assert three.duration_s == pytest.approx(3 * ftp.duration_s + 2 * step)
    assert three.distance_km == pytest.approx(3 * ftp.distance_km)
    np.testing.assert_array_equal(three.speed_at(ftp.time_s + 2 * (ftp.duration_s + step)), ftp.speed_mps)
    assert ftp.repeated(1) is ftp


def test_a_cycle_that_ends_moving_cannot_be_repeated():
    cycle = DriveCycle("ramp", [0.0, 10.0], [0.0, 5.0], [0.0, 0.0], "test", ())
    with pytest.raises(CycleError, match="ends at 18 km/h but starts at 0 km/h"):
        cycle.repeated(2)
    with pytest.raises(CycleError, match="at least 1, got 0"):
        hh.load_cycle("eudc").repeated(0)


def _write_in_place(rows, ts, d, q):
    """Fill rows as the integrator does: as many as the block has free, then ask again."""
    done = 0
    while done < len(ts):
        out_t, out_x = rows.free_rows()
        n = min(len(ts) - done, out_t.shape[0])
        out_t[:n] = ts[done:done + n]
        out_x[:n] = np.column_stack([ts[done:done + n]] * out_x.shape[1])
        rows.take(n, d, q)
        done += n


@pytest.mark.parametrize("expected_rows", [0, 7, 18])
def test_trace_rows_keep_every_row_in_order_across_blocks(expected_rows):
    rows = TraceRows(3, 2, 1, block_rows=4, expected_rows=expected_rows)
    expected_t = []
    for k in range(3):  # single rows and rows written in place, crossing block boundaries
        t0 = 10.0 * k
        rows.append(t0, np.array([t0, 1.0, 2.0]), np.array([k, 1]), np.array([0.5 * k]))
        block_t = t0 + np.arange(1.0, 6.0)
        _write_in_place(rows, block_t, np.array([k, 2]), np.array([k]))
        expected_t += [t0, *block_t]
    t, x, d, q = rows.arrays()
    assert len(rows) == 18
    np.testing.assert_array_equal(t, expected_t)
    np.testing.assert_array_equal(x[:, 0], expected_t)
    assert d.dtype == np.int64 and d.shape == (18, 2) and q.shape == (18, 1)
    np.testing.assert_array_equal(d[:, 1], [1, 2, 2, 2, 2, 2] * 3)
    assert rows.arrays()[0] is t  # joined once
    # rows that fit the first block come back as views of it; more are joined into new arrays
    assert (t.base is not None) == (expected_rows >= 18)


def test_free_rows_opens_a_block_with_as_many_rows_as_asked():
    rows = TraceRows(3, 2, 1, block_rows=4)
    rows.append(0.0, np.zeros(3), np.zeros(2, dtype=np.int64), np.zeros(1))
    out_t, out_x = rows.free_rows(10)  # 3 free rows left in the first block: a new one of 10
    assert out_t.shape == (10,) and out_x.shape == (10, 3)
    out_t[:2] = [1.0, 2.0]
    out_x[:2] = 7.0
    rows.take(2, np.array([3, 4]), np.array([0.5]))
    t, x, d, q = rows.arrays()
    np.testing.assert_array_equal(t, [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(d[1:], [[3, 4], [3, 4]])
    assert x[2, 1] == 7.0 and q[2, 0] == 0.5


@pytest.fixture(scope="module")
def ten_ftp75():
    return hh.simulate(hh.load_cycle("ftp75").repeated(10), strategy="hybrid", ecms_lambda=ECMS_LAMBDA,
                       output_step_s=1.0)


def test_ten_ftp75_back_to_back_complete_with_a_closed_ledger(ten_ftp75):
    r, ftp = ten_ftp75, hh.load_cycle("ftp75")
    assert r.duration_s == pytest.approx(10 * ftp.duration_s + 9.0)
    assert r.duration_s / 3600.0 > 5.0
    assert r.distance_km == pytest.approx(10 * ftp.distance_km, rel=5e-3)
    assert abs(r.energy_residual_pct) < 0.1
    assert 0.0 < r.soc_min <= r.soc_max < 1.0
    assert r.speed_max_error_kmh < 3.0


def test_decimated_trace_of_ten_ftp75_holds_one_row_a_second_plus_the_event_rows(ten_ftp75):
    r = ten_ftp75
    t = r.trace["t_s"]
    uniform = t[r.trace.uniform]
    np.testing.assert_allclose(np.diff(uniform), 1.0, atol=1e-9)
    # two rows at each event (before and after its reset) and the final row
    assert len(r.trace) <= uniform.size + 2 * len(r.events) + 1
    assert uniform.size == pytest.approx(r.duration_s, abs=1.0)
