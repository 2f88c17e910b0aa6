"""`hybrid-hev compare` and `run --lambda`."""

import json

from hybrid_hev.cli import main


def test_compare_writes_both_strategies_with_the_thesis_reference(tmp_path, capsys):
    out = tmp_path / "compare.json"
    assert main(["compare", "eudc", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "Table 3.2 clutch couplings" in text and "Table 3.4 fuel consumption" in text
    data = json.loads(out.read_text())
    ours, thesis = data["eudc"]["hybrid"]["ours"], data["eudc"]["hybrid"]["thesis"]
    assert thesis["clutch_couplings"] == 7 and thesis["fuel_l_per_100km"] == 5.27
    assert abs(ours["soc_drift"]) < 0.002
    assert ours["fuel_l_per_100km"] < data["eudc"]["ice"]["ours"]["fuel_l_per_100km"]
    assert data["eudc"]["ice"]["result"]["strategy"] == "ice"
    # Table 3.5: emissions after the catalyst beside the thesis's, and before it
    assert "Table 3.5 emissions of EUDC" in text
    assert thesis["co_g_per_km"] == 0.04 and thesis["nox_g_per_km"] == 0.01
    for species in ("co", "hc", "nox"):
        assert ours[f"{species}_g_per_km"] == data["eudc"]["hybrid"]["result"]["emissions_g_per_km"][species]
        assert 0.0 < ours[f"{species}_g_per_km"] < ours[f"{species}_before_cat_g_per_km"]


def test_run_with_a_fixed_lambda_reports_it(tmp_path, capsys):
    out = tmp_path / "run.json"
    assert main(["run", "eudc", "--lambda", "3.0", "--quiet", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["ecms_lambda"] == 3.0 and data["lambda_calibration_runs"] == 0


def test_bad_lambda_is_a_one_line_error(capsys):
    assert main(["run", "eudc", "--lambda", "sometimes"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --lambda")
