"""ECMS split (thesis eq. 2.18-2.20) and the charge-sustaining calibration of lambda."""

import numpy as np
import pytest

import hybrid_hev as hh
from hybrid_hev.control.ecms import ecms_split, electrochemical_power_slope, hamiltonian

# machine and battery of the bundled vehicle, engine friction at the operating speed
R_EM, K_T, U_OC, R_BAT, ETA_I = 0.025, 0.45, 286.5, 0.15, 0.38


@pytest.mark.parametrize("t_req, w, lam, t_fr", [
    (60.0, 150.0, 2.6, 18.0), (150.0, 250.0, 2.6, 22.0), (20.0, 300.0, 2.55, 25.0), (-30.0, 200.0, 2.6, 20.0),
    (100.0, 120.0, 3.5, 17.0), (100.0, 120.0, 1.5, 17.0), (250.0, 400.0, 2.7, 30.0), (5.0, 110.0, 2.62, 16.0),
])
def test_split_is_the_minimum_of_the_hamiltonian_on_a_fine_grid(t_req, w, lam, t_fr):
    """Brute force over T_ICE on a 0.01 N m grid within the same limits gives the same optimum."""
    t_ice_min, t_ice_max, t_em_min, t_em_max = -t_fr, 180.0, -135.0, 135.0
    t_ice, t_em = ecms_split(t_req, w, lam, t_ice_min, t_ice_max, t_em_min, t_em_max, ETA_I, R_EM, K_T, U_OC,
                             R_BAT)
    assert t_ice + t_em == pytest.approx(t_req)
    lo, hi = max(t_ice_min, t_req - t_em_max), min(t_ice_max, t_req - t_em_min)
    grid = np.arange(lo, hi + 1e-9, 0.01)
    h = np.array([hamiltonian(g, t_req, w, lam, t_fr, ETA_I, R_EM, K_T, U_OC, R_BAT) for g in grid])
    best = grid[np.argmin(h)]
    assert abs(t_ice - best) <= 0.01 + 1e-9
    assert hamiltonian(t_ice, t_req, w, lam, t_fr, ETA_I, R_EM, K_T, U_OC, R_BAT) <= h.min() + 1e-6


@pytest.mark.parametrize("t_req, w, lam, t_fr", [
    (60.0, 150.0, 2.6, 18.0), (150.0, 250.0, 2.6, 22.0), (20.0, 300.0, 2.55, 25.0), (5.0, 110.0, 2.62, 16.0),
    (100.0, 160.0, 2.8, 17.0), (-30.0, 200.0, 2.7, 20.0), (-10.0, 250.0, 2.9, 20.0),
])
@pytest.mark.parametrize("r_bat", [R_BAT, 0.0])
def test_an_interior_split_is_stationary_to_rounding(t_req, w, lam, t_fr, r_bat):
    """Inside the limits dH/dT_ICE = w/eta - lambda dP_ech/dT_em vanishes, to rounding (eq. 2.18-2.20):
    the split is the Hamiltonian's exact minimum, smooth in the state."""
    t_ice, t_em = ecms_split(t_req, w, lam, -t_fr, 180.0, -135.0, 135.0, ETA_I, R_EM, K_T, U_OC, r_bat)
    assert -t_fr < t_ice < 180.0 and -135.0 < t_em < 135.0
    fuel_slope = w / ETA_I
    slope = fuel_slope - lam * electrochemical_power_slope(t_em, w, R_EM, K_T, U_OC, r_bat)
    assert abs(slope) <= 1e-10 * fuel_slope


@pytest.mark.parametrize("t_req, w, lam", [(60.0, 150.0, 2.6), (20.0, 300.0, 2.55)])
def test_without_copper_loss_the_split_is_still_stationary(t_req, w, lam):
    """R_em = 0 takes the closed form's limit a -> 0: the battery's loss alone makes H convex."""
    t_ice, t_em = ecms_split(t_req, w, lam, -18.0, 180.0, -135.0, 135.0, ETA_I, 0.0, K_T, U_OC, R_BAT)
    assert -18.0 < t_ice < 180.0 and -135.0 < t_em < 135.0
    slope = w / ETA_I - lam * electrochemical_power_slope(t_em, w, 0.0, K_T, U_OC, R_BAT)
    assert abs(slope) <= 1e-10 * w / ETA_I


def test_cheap_electricity_drives_electrically_and_dear_electricity_charges():
    """lambda below ~1/eta favours the EM, far above it shifts the engine's load point up to charge."""
    args = (-18.0, 180.0, -135.0, 135.0, ETA_I, R_EM, K_T, U_OC, R_BAT)
    t_ice_cheap, _ = ecms_split(50.0, 200.0, 1.0, *args)
    t_ice_dear, t_em_dear = ecms_split(50.0, 200.0, 6.0, *args)
    assert t_ice_cheap == pytest.approx(-18.0)      # engine on fuel cut, EM carries the demand
    assert t_em_dear < 0.0 and t_ice_dear > 50.0     # engine above demand, EM generating


@pytest.fixture(scope="module")
def calibrations():
    vehicle = hh.load_vehicle()
    return {c: hh.calibrate_lambda(vehicle, hh.load_cycle(c)) for c in hh.bundled_cycles()}


@pytest.mark.parametrize("cycle", ["eudc", "ftp75", "hwfet", "nedc", "udds"])
def test_calibrated_hybrid_is_charge_sustaining_within_twelve_simulations(calibrations, cycle):
    cal = calibrations[cycle]
    assert abs(cal.soc_drift) < 0.002
    assert cal.simulations <= 12
    assert cal.iterations[-1] == (cal.ecms_lambda, cal.soc_drift)
    r = hh.simulate(cycle, strategy="hybrid")        # auto lambda: the cached calibration, one more run
    assert r.ecms_lambda == cal.ecms_lambda
    assert abs(r.soc_final - r.soc_initial) < 0.002


def test_calibrated_hybrid_saves_more_fuel_in_town_than_on_the_highway():
    """Thesis Table 3.4: less fuel than the ICE car on both cycles, the larger saving on FTP-75."""
    saving = {}
    for cycle in ("eudc", "ftp75"):
        hybrid = hh.simulate(cycle, strategy="hybrid")
        ice = hh.simulate(cycle, strategy="ice")
        assert hybrid.fuel_l_per_100km < ice.fuel_l_per_100km
        assert hybrid.clutch_dissipated_energy_j < ice.clutch_dissipated_energy_j
        saving[cycle] = 1.0 - hybrid.fuel_l_per_100km / ice.fuel_l_per_100km
    assert saving["ftp75"] > saving["eudc"]


def test_calibration_raises_when_no_lambda_can_sustain_charge():
    """Starting at SOC 0.2 the supervisor charges to 0.5 whatever lambda is: no lambda ends at 0.2."""
    vehicle = hh.load_vehicle().replace(**{"battery.initial_soc": 0.2})
    with pytest.raises(hh.CalibrationError, match="lambda"):
        hh.calibrate_lambda(vehicle, hh.load_cycle("eudc"))


def test_fixed_lambda_is_used_as_given():
    r = hh.simulate("eudc", strategy="hybrid", ecms_lambda=3.0)
    assert r.ecms_lambda == 3.0 and r.lambda_calibration_runs == 0
    with pytest.raises(ValueError, match="ecms_lambda"):
        hh.simulate("eudc", strategy="hybrid", ecms_lambda="often")
