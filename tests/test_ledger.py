"""The energy ledger closes on every bundled cycle and strategy (issue 8: residual below 0.1 % of the
energy supplied). EUDC and FTP-75 with calibrated lambda are in test_simulation.py; here every cycle
runs the hybrid with a fixed lambda (the ledger must close whatever the torque split), the ICE car,
and the electric car on the cycles it can drive (from SOC 0.9; docs/validation.md lists the others)."""

import pytest

import hybrid_hev as hh

RESIDUAL_LIMIT_PCT = 0.1
ECMS_LAMBDA = 2.6
CASES = [(c, s) for c in hh.bundled_cycles() for s in ("hybrid", "ice")] + [("eudc", "electric"), ("udds", "electric")]


@pytest.mark.parametrize("cycle, strategy", CASES)
def test_ledger_closes_on_every_bundled_cycle(cycle, strategy):
    changes = {"supervisor.ecms_lambda": ECMS_LAMBDA}
    if strategy == "electric":
        changes["battery.initial_soc"] = 0.9
    vehicle = hh.load_vehicle().replace(**changes)
    r = hh.simulate(cycle, vehicle, strategy=strategy, ecms_lambda="vehicle")
    e = r.energy_j
    supplied = abs(e["engine_work"]) + abs(e["battery_electrochemical"]) + abs(e["starter"])
    assert supplied > 1e6  # a whole cycle: megajoules
    assert abs(r.energy_residual_j) < RESIDUAL_LIMIT_PCT / 100.0 * supplied
    assert r.energy_residual_pct == pytest.approx(100.0 * r.energy_residual_j / supplied)
    # losses are losses, and the road takes most of what is supplied
    for loss in ("battery_loss", "machine_copper_loss", "clutch_slip", "clutch_lockup", "friction_brakes",
                 "road_resistance", "viscous_damping"):
        assert e[loss] >= 0.0, loss
    assert e["road_resistance"] > 0.3 * supplied


def test_report_lists_every_ledger_item_and_the_residual():
    from rich.console import Console

    from hybrid_hev.report import print_summary
    from hybrid_hev.result import LEDGER_SPENT, LEDGER_SUPPLIED

    r = hh.simulate("eudc", strategy="hybrid", ecms_lambda=ECMS_LAMBDA)
    console = Console(record=True, width=120, color_system=None)
    print_summary(r, console)
    lines = console.export_text().splitlines()
    start = [line.rstrip() for line in lines].index("energy ledger")
    table = "\n".join(lines[start:start + 25])
    for key in LEDGER_SUPPLIED + LEDGER_SPENT:
        row = next(line for line in table.splitlines() if f" {key.replace('_', ' ')} " in line)
        assert f"{r.energy_j[key] / 1e3:.3f}" in row, key
    residual = next(line for line in table.splitlines() if " residual " in line)
    assert f"{r.energy_residual_pct:.4f}" in residual
    # the rows are the whole ledger: supplied = spent + residual
    assert sum(r.energy_j[k] for k in LEDGER_SUPPLIED) == pytest.approx(
        r.energy_residual_j + sum(r.energy_j[k] for k in LEDGER_SPENT), rel=1e-12)
