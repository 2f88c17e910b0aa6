"""Mean value engine model and its control unit against their analytic responses (Eriksson & Nielsen
2014, ch. 7-8), the ECMS fuel map against the model's steady state, and the engine on whole cycles."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hybrid_hev as hh
from hybrid_hev.drive_cycle import DriveCycle
from hybrid_hev.control.ecu import engine_rates, engine_unit
from hybrid_hev.layout import N_STATE, X_FILM, X_LAMBDA_DELAY, X_LAMBDA_SENSOR, X_P_IM, X_Z_LAMBDA
from hybrid_hev.parameters import model_parameters
from hybrid_hev.physics.engine import (cylinder_air_flow, full_load_torque, motoring_torque, steady_fuel_line,
                                       throttle_for_pressure, volumetric_efficiency)

ENGINE_STATES = [X_P_IM, X_FILM, X_LAMBDA_DELAY, X_LAMBDA_SENSOR, X_Z_LAMBDA]
SPEED = 2000.0 * math.pi / 30.0  # [rad/s]


def params(**changes):
    """The engine model's parameters (``model_parameters(...).engine_model``)."""
    return model_parameters(hh.load_vehicle().replace(**changes), "ice").engine_model


def integrate(p, rates, y0, t_end, t_eval):
    """Engine states under ``rates(x, dxdt)`` at constant speed, to tight tolerances."""
    def rhs(t, y):
        x = np.zeros(N_STATE)
        x[ENGINE_STATES] = y
        dxdt = np.zeros(N_STATE)
        rates(x, dxdt)
        return dxdt[ENGINE_STATES]
    sol = solve_ivp(rhs, (0.0, t_end), y0, method="Radau", rtol=1e-10, atol=[1e-6, 1e-14, 1e-11, 1e-11, 1e-11],
                    t_eval=t_eval)
    assert sol.success
    return sol.y


def steady_states(p, p_im):
    """Engine states in equilibrium at manifold pressure p_im with lambda = 1 (film full for its flow)."""
    m_fi = cylinder_air_flow(p_im, SPEED, p) / p.stoichiometric_air_fuel_ratio
    return np.array([p_im, p.film_fraction * p.film_time_constant_s * m_fi, 1.0, 1.0, 0.0])


@pytest.mark.parametrize("p_from, p_to", [(30e3, 45e3), (45e3, 30e3)], ids=["tip-in", "tip-out"])
def test_throttle_step_fills_the_manifold_with_its_time_constant(p_from, p_to):
    """Choked throttle (p_im / p_amb < 0.528): constant inflow, cylinder flow linear in p_im, hence a
    first-order response with tau = 4 pi V_im / (eta_vol V_d w)."""
    p = params()
    u = throttle_for_pressure(p_to, SPEED, p)
    tau = 4 * math.pi * p.intake_manifold_volume_m3 / (volumetric_efficiency(SPEED, p)
                                                             * p.displacement_m3 * SPEED)
    t = np.linspace(0.0, 5 * tau, 501)
    y = integrate(p, lambda x, dxdt: engine_rates(x, u, 1.0, SPEED, True, p, dxdt), steady_states(p, p_from),
                  t[-1], t)
    analytic = p_to + (p_from - p_to) * np.exp(-t / tau)
    assert np.abs(y[0] - analytic).max() < 0.01 * abs(p_to - p_from)
    t63 = np.interp(0.632, (y[0] - p_from) / (p_to - p_from), t)  # monotonic response
    assert t63 == pytest.approx(tau * -math.log(1 - 0.632), rel=0.01)
    assert 0.05 < tau < 0.2  # a 2.0 l engine at 2000 rpm fills its manifold in about a tenth of a second


def _lambda_during_step(p, p_from, p_to, t):
    """Lambda [-] at times t after a throttle step from the steady state at p_from to that at p_to."""
    u = throttle_for_pressure(p_to, SPEED, p)
    y = integrate(p, lambda x, dxdt: engine_rates(x, u, 1.0, SPEED, True, p, dxdt), steady_states(p, p_from),
                  t[-1], t)
    lam = np.empty_like(t)
    for k in range(t.size):
        x = np.zeros(N_STATE)
        x[ENGINE_STATES] = y[:, k]
        lam[k] = engine_rates(x, u, 1.0, SPEED, True, p, np.zeros(N_STATE))[3]
    return lam


@pytest.mark.parametrize("p_from, p_to", [(30e3, 45e3), (45e3, 30e3)], ids=["tip-in", "tip-out"])
def test_wall_film_makes_lambda_leave_one_as_the_x_tau_model_predicts(p_from, p_to):
    """Feedback off, the fuel follows the air charge, the film lags it: with m_fi = b2 + (b1 - b2) e^(-t/tau_m),
    m_film = X tau_f b2 + A e^(-t/tau_f) + B e^(-t/tau_m), B = X (b1 - b2) / (1/tau_f - 1/tau_m); lambda =
    m_fi / ((1 - X) m_fi + m_film / tau_f). Lean on tip-in, rich on tip-out."""
    p = params(**{"engine.lambda_control_kp": 0.0, "engine.lambda_control_ki_per_s": 0.0,
                  "engine.film_compensation": 0.0})
    tau_m = 4 * math.pi * p.intake_manifold_volume_m3 / (volumetric_efficiency(SPEED, p)
                                                               * p.displacement_m3 * SPEED)
    x_f, tau_f = p.film_fraction, p.film_time_constant_s
    b1, b2 = (cylinder_air_flow(v, SPEED, p) / p.stoichiometric_air_fuel_ratio for v in (p_from, p_to))
    t = np.linspace(0.0, 2.0, 2001)
    b = b2 + (b1 - b2) * np.exp(-t / tau_m)
    big_b = x_f * (b1 - b2) / (1 / tau_f - 1 / tau_m)
    big_a = x_f * tau_f * (b1 - b2) - big_b
    film = x_f * tau_f * b2 + big_a * np.exp(-t / tau_f) + big_b * np.exp(-t / tau_m)
    analytic = b / ((1 - x_f) * b + film / tau_f)

    lam = _lambda_during_step(p, p_from, p_to, t)
    excursion = analytic - 1.0
    peak = np.argmax(np.abs(excursion))
    assert (lam[peak] - 1.0) == pytest.approx(excursion[peak], rel=0.01)
    assert np.abs(lam - analytic).max() < 0.01 * abs(excursion[peak])
    assert (excursion[peak] > 0.02) if p_to > p_from else (excursion[peak] < -0.02)


@pytest.mark.parametrize("p_from, p_to", [(30e3, 45e3), (45e3, 30e3)], ids=["tip-in", "tip-out"])
def test_transient_fuel_compensation_cancels_the_film_in_proportion_to_its_gain(p_from, p_to):
    """The inverse x-tau model: with gain 1 the cylinders get exactly the fuel of the air charge (lambda
    stays 1 while the injection is positive); a gain in between leaves a smaller excursion of the
    same sign than none."""
    t = np.linspace(0.0, 2.0, 401)
    peak = {}
    for gain in (0.0, 0.8, 1.0):
        p = params(**{"engine.lambda_control_kp": 0.0, "engine.lambda_control_ki_per_s": 0.0,
                      "engine.film_compensation": gain})
        excursion = _lambda_during_step(p, p_from, p_to, t) - 1.0
        peak[gain] = excursion[np.argmax(np.abs(excursion))]
    assert abs(peak[1.0]) < 1e-9
    assert 0.0 < peak[0.8] / peak[0.0] < 0.5
    assert abs(peak[0.0]) > 0.02


def test_cranking_leaves_the_manifold_at_the_closed_throttle_steady_state_at_idle():
    """The pressure the engine-start reset sets: at idle with the throttle closed, the leak flow into the
    manifold equals the cylinders' draw (dp_im/dt = 0), below ambient."""
    p = model_parameters(hh.load_vehicle(), "hybrid")
    x = np.zeros(N_STATE)
    x[X_P_IM] = p.engine_cranking_manifold_pressure_pa
    x[X_LAMBDA_DELAY] = x[X_LAMBDA_SENSOR] = 1.0
    dxdt = np.zeros(N_STATE)
    engine_rates(x, 0.0, 1.0, p.engine_idle_speed_rad_s, True, p.engine_model, dxdt)
    assert 0.1 * p.engine_model.ambient_pressure_pa < x[X_P_IM] < 0.5 * p.engine_model.ambient_pressure_pa
    assert abs(dxdt[X_P_IM]) < 1e-9 * x[X_P_IM]


def test_lambda_sensor_reads_through_its_pade_delay_and_lag():
    """Sensor states at 0.9, exhaust at lambda = 1 (feedback off): G(s) = (1 - sT/2) / ((1 + sT/2)(1 + s tau))
    has the step response 1 + A e^(-2t/T) + B e^(-t/tau), A = -2 / (1 - 2 tau/T), B = -(1 + T/(2 tau)) /
    (1 - T/(2 tau))."""
    p = params(**{"engine.lambda_control_kp": 0.0, "engine.lambda_control_ki_per_s": 0.0,
                  "engine.lambda_sensor_time_constant_s": 0.07})
    big_t, tau = p.lambda_sensor_delay_s, p.lambda_sensor_time_constant_s
    y0 = steady_states(p, 40e3)
    y0[2] = y0[3] = 0.9
    u = throttle_for_pressure(40e3, SPEED, p)
    t = np.linspace(0.0, 1.0, 1001)
    y = integrate(p, lambda x, dxdt: engine_rates(x, u, 1.0, SPEED, True, p, dxdt), y0, t[-1], t)
    a = -2 / (1 - 2 * tau / big_t)
    b = -(1 + big_t / (2 * tau)) / (1 - big_t / (2 * tau))
    analytic = 0.9 + 0.1 * (1 + a * np.exp(-2 * t / big_t) + b * np.exp(-t / tau))
    assert np.abs(y[3] - analytic).max() < 1e-3 * 0.1


@pytest.mark.parametrize("torque, rpm", [(20.0, 1200.0), (60.0, 2000.0), (100.0, 3000.0), (5.0, 4000.0)])
def test_ecms_fuel_map_is_the_engine_steady_state(torque, rpm):
    """Torque control to equilibrium (lambda feedback on): brake torque = request, lambda = 1 and the
    injected fuel equals the ECMS fuel line P_fuel = (T + T_0) w / eta_eff."""
    p = params()
    w = rpm * math.pi / 30.0

    def rates(x, dxdt):
        engine_unit(x, torque, torque, w, True, p, dxdt)

    y = integrate(p, rates, np.array([p.ambient_pressure_pa / 2, 0.0, 1.0, 1.0, 0.0]), 20.0,
                  np.array([20.0]))
    x = np.zeros(N_STATE)
    x[ENGINE_STATES] = y[:, -1]
    t_ice, _, share, _, m_fi, _, lam, _ = engine_unit(x, torque, torque, w, True, p, np.zeros(N_STATE))
    t_zero, eta = steady_fuel_line(w, p)
    assert share == 1.0 and lam == pytest.approx(1.0, abs=1e-6)
    assert t_ice == pytest.approx(torque, abs=1e-4)
    assert m_fi * p.fuel_lower_heating_value_j_per_kg == pytest.approx((torque + t_zero) * w / eta, rel=1e-5)


@pytest.mark.parametrize("rpm", [1000.0, 2500.0, 4000.0, 5500.0])
def test_full_load_curve_is_the_wide_open_steady_state(rpm):
    model = model_parameters(hh.load_vehicle(), "ice")
    p = model.engine_model
    w = rpm * math.pi / 30.0

    def rates(x, dxdt):
        engine_unit(x, 1e4, 1e4, w, True, p, dxdt)

    y = integrate(p, rates, steady_states(p, 50e3), 20.0, np.array([20.0]))
    x = np.zeros(N_STATE)
    x[ENGINE_STATES] = y[:, -1]
    t_ice, throttle, *_ = engine_unit(x, 1e4, 1e4, w, True, p, np.zeros(N_STATE))
    wot = full_load_torque(w, model.engine_full_load_speed_rad_s, model.engine_full_load_torque_nm)
    assert throttle == 1.0
    assert t_ice == pytest.approx(wot, rel=2e-3)  # the curve is tabulated at 64 speeds
    assert 120.0 < wot < 200.0  # a 2.0 l naturally aspirated engine


def test_overrun_cuts_the_fuel_and_the_engine_motors():
    p = params()
    w = 2500.0 * math.pi / 30.0
    request = motoring_torque(w, p) - 10.0

    def rates(x, dxdt):
        engine_unit(x, request, request, w, True, p, dxdt)

    y = integrate(p, rates, steady_states(p, 50e3), 5.0, np.array([5.0]))
    x = np.zeros(N_STATE)
    x[ENGINE_STATES] = y[:, -1]
    t_ice, throttle, share, _, m_fi, *_ = engine_unit(x, request, request, w, True, p, np.zeros(N_STATE))
    assert throttle == 0.0 and share == 0.0 and m_fi == 0.0
    assert t_ice == pytest.approx(motoring_torque(w, p), rel=1e-3)


# --- the engine on whole cycles -------------------------------------------------------------------

@pytest.fixture(scope="module")
def runs():
    return {(c, s): hh.simulate(c, strategy=s) for c in ("eudc", "ftp75") for s in ("ice", "hybrid")}


def steady_samples(r, window_s=2.0, air_band=0.05):
    """Output samples outside transients: the engine has fired fully for window_s and its air flow has
    stayed within +-air_band / 2 of its mean over that window."""
    tr = r.trace
    u = tr.uniform
    air, share = tr["air_flow_kg_s"][u], tr["firing_share"][u]
    n = int(round(window_s / 0.1))
    firing = (share == 1.0) & (air > 0.0)
    steady = np.zeros(air.size, dtype=bool)
    for i in range(n, air.size):
        a = air[i - n:i + 1]
        steady[i] = firing[i - n:i + 1].all() and a.max() - a.min() <= air_band * a.mean()
    return tr["lambda"][u][steady]


@pytest.mark.parametrize("cycle", ["eudc", "ftp75"])
@pytest.mark.parametrize("strategy", ["ice", "hybrid"])
def test_lambda_stays_near_one_outside_transients(runs, cycle, strategy):
    lam = steady_samples(runs[cycle, strategy])
    assert lam.size > 50
    assert lam.min() >= 0.95 and lam.max() <= 1.05


@pytest.mark.parametrize("cycle", ["eudc", "ftp75"])
def test_lambda_leaves_one_in_transients(runs, cycle):
    """The film the compensation leaves: lean on tip-ins and rich on tip-outs, by more than 2 %, far
    beyond the band lambda holds in steady driving (within 0.3 % on both cycles)."""
    r = runs[cycle, "ice"]
    steady = steady_samples(r)
    assert steady.min() > 0.99 and steady.max() < 1.01
    lam = r.trace["lambda"][r.trace["firing_share"] == 1.0]
    assert lam.max() > 1.02 and lam.min() < 0.98


@pytest.mark.parametrize("cycle, thesis", [("eudc", 6.61), ("ftp75", 8.12)])
def test_conventional_car_uses_as_much_fuel_as_a_mid_size_petrol_car(runs, cycle, thesis):
    """5-12 L/100 km: a mid-size 2.0 l petrol car (thesis Table 3.4: 8.12 FTP-75, 6.61 EUDC)."""
    assert 5.0 < runs[cycle, "ice"].fuel_l_per_100km < 12.0


@pytest.mark.parametrize("cycle", ["eudc", "ftp75"])
@pytest.mark.parametrize("species", ["co", "hc", "nox"])
def test_hybrid_emits_less_than_the_conventional_car(runs, cycle, species):
    """Thesis Tables 3.5 and 3.6, after the catalyst and before it."""
    hybrid, ice = runs[cycle, "hybrid"], runs[cycle, "ice"]
    assert 0.0 < hybrid.emissions_g_per_km[species] < ice.emissions_g_per_km[species]
    assert 0.0 < hybrid.emissions_before_cat_g_per_km[species] < ice.emissions_before_cat_g_per_km[species]
    assert ice.emissions_g_per_km[species] < ice.emissions_before_cat_g_per_km[species]  # the catalyst works


def test_the_catalyst_converts_from_light_off_after_a_cold_start_and_at_once_after_a_hot_one():
    """Tailpipe equals engine-out until light-off (60 s) on a cold start; a hot start converts from
    the first second, the engine-out emissions being the same."""
    ftp = hh.load_cycle("ftp75")
    first = ftp.time_s <= 120.0
    runs = {start: hh.simulate(DriveCycle("ftp75_120s", ftp.time_s[first], ftp.speed_mps[first],
                                          ftp.grade_rad[first], "ftp75, first 120 s", (f"start: {start}",)),
                               strategy="ice")
            for start in ("cold", "hot")}
    light_off = hh.load_vehicle().catalyst.light_off_time_s
    for start, r in runs.items():
        tr = r.trace
        before = tr["t_s"] <= light_off
        assert r.cold_start is (start == "cold")
        converted = tr["co_tailpipe_kg"] < tr["co_engine_out_kg"] * (1 - 1e-9)
        assert converted[~before].any()
        assert bool(converted[before & (tr["t_s"] > 2.0)].any()) == (start == "hot")
    cold, hot = runs["cold"], runs["hot"]
    assert cold.emissions_before_cat_g_per_km == pytest.approx(hot.emissions_before_cat_g_per_km, rel=1e-12)
    for species in ("co", "hc", "nox"):
        assert hot.emissions_g_per_km[species] < cold.emissions_g_per_km[species]
