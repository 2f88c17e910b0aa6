"""The compiled flow asked for its dynamic states alone, or for its guard signals alone: the same
derivatives and signals bit for bit, nothing written beyond what was asked, in every location the bundled
cycles visit."""

import numpy as np
import pytest

import hybrid_hev as hh
from hybrid_hev.layout import D_ICE_ON, N_DYNAMIC, N_SIGNAL, N_STATE, X_I_EM, X_SOC, X_Z_DRIVER
from hybrid_hev.model import evaluate


@pytest.fixture(scope="module", params=[("ftp75", "hybrid"), ("udds", "ice")], ids=lambda case: "-".join(case))
def rows(request):
    """Every 7th trace row of a run as the flow's arguments, with the full flow's derivatives and signals
    there."""
    cycle, strategy = request.param
    result = hh.simulate(cycle, strategy=strategy, **({"ecms_lambda": 2.4} if strategy == "hybrid" else {}))
    t, x, d, q, params, data = result.trace._aux_inputs
    sampled = []
    for k in range(0, t.shape[0], 7):
        full, sig_full = np.empty(N_STATE), np.zeros(16)
        evaluate(t[k], x[k], d[k], q[k], params, data, full, sig_full, np.zeros(16))
        sampled.append(((t[k], x[k], d[k], q[k], params, data), full, sig_full))
    return sampled


def test_the_dynamic_part_alone_is_the_full_flows_and_writes_nothing_beyond(rows):
    sig_part = np.zeros(16)
    buffer = np.empty(N_STATE)
    for args, full, sig_full in rows:
        buffer[:] = np.nan
        evaluate(*args, buffer[:N_DYNAMIC], sig_part, np.zeros(16))
        assert np.array_equal(buffer[:N_DYNAMIC], full[:N_DYNAMIC])
        assert np.array_equal(sig_part, sig_full)
        assert np.isnan(buffer[N_DYNAMIC:]).all()  # the quadratures were left out, not written past the view
        assert np.any(full[N_DYNAMIC:] != 0.0) or not args[2][D_ICE_ON]  # a running engine burns fuel: they do exist
    assert len({args[2].tobytes() for args, _, _ in rows}) > 10


def test_the_guard_signals_alone_are_the_full_flows_and_leave_the_derivatives_out(rows):
    sig_alone = np.zeros(16)
    buffer = np.empty(N_DYNAMIC)
    for args, _, sig_full in rows:
        buffer[:] = np.nan
        sig_alone[:] = np.nan
        evaluate(*args, buffer, sig_alone, np.zeros(0))
        assert np.array_equal(sig_alone[:N_SIGNAL], sig_full[:N_SIGNAL])  # every signal written, the same
        assert np.isnan(buffer[[X_I_EM, X_SOC, X_Z_DRIVER]]).all()  # the derivatives were left out
    assert len({args[2].tobytes() for args, _, _ in rows}) > 10
