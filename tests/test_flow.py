"""The compiled flow asked for its dynamic states alone, or for its guard signals alone: the same
derivatives and signals bit for bit, nothing written beyond what was asked, in every location the bundled
cycles visit."""

import numpy as np
import pytest

import hybrid_hev as hh
from hybrid_hev.layout import D_ICE_ON, N_DYNAMIC, N_SIGNAL, N_STATE, X_I_EM, X_SOC, X_Z_DRIVER
from hybrid_hev.model import evaluate


@pytest.mark.parametrize("cycle, strategy", [("ftp75", "hybrid"), ("udds", "ice")])
def test_the_dynamic_part_alone_is_the_full_flows_and_writes_nothing_beyond(cycle, strategy):
    result = hh.simulate(cycle, strategy=strategy, **({"ecms_lambda": 2.4} if strategy == "hybrid" else {}))
    t, x, d, q, params, data = result.trace._aux_inputs
    full, sig_full, sig_part = np.empty(N_STATE), np.zeros(16), np.zeros(16)
    buffer = np.empty(N_STATE)
    locations = set()
    for k in range(0, t.shape[0], 7):
        evaluate(t[k], x[k], d[k], q[k], params, data, full, sig_full, np.zeros(16))
        buffer[:] = np.nan
        evaluate(t[k], x[k], d[k], q[k], params, data, buffer[:N_DYNAMIC], sig_part, np.zeros(16))
        assert np.array_equal(buffer[:N_DYNAMIC], full[:N_DYNAMIC])
        assert np.array_equal(sig_part, sig_full)
        assert np.isnan(buffer[N_DYNAMIC:]).all()  # the quadratures were left out, not written past the view
        assert np.any(full[N_DYNAMIC:] != 0.0) or not d[k, D_ICE_ON]  # a running engine burns fuel: they do exist
        locations.add(d[k].tobytes())
    assert len(locations) > 10


@pytest.mark.parametrize("cycle, strategy", [("ftp75", "hybrid"), ("udds", "ice")])
def test_the_guard_signals_alone_are_the_full_flows_and_leave_the_derivatives_out(cycle, strategy):
    result = hh.simulate(cycle, strategy=strategy, **({"ecms_lambda": 2.4} if strategy == "hybrid" else {}))
    t, x, d, q, params, data = result.trace._aux_inputs
    full, sig_full, sig_alone = np.empty(N_STATE), np.zeros(16), np.zeros(16)
    buffer = np.empty(N_DYNAMIC)
    locations = set()
    for k in range(0, t.shape[0], 7):
        evaluate(t[k], x[k], d[k], q[k], params, data, full, sig_full, np.zeros(16))
        buffer[:] = np.nan
        sig_alone[:] = np.nan
        evaluate(t[k], x[k], d[k], q[k], params, data, buffer, sig_alone, np.zeros(0))
        assert np.array_equal(sig_alone[:N_SIGNAL], sig_full[:N_SIGNAL])  # every signal written, the same
        assert np.isnan(buffer[[X_I_EM, X_SOC, X_Z_DRIVER]]).all()  # the derivatives were left out
        locations.add(d[k].tobytes())
    assert len(locations) > 10
