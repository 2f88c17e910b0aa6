"""Engine control unit: throttle from the torque request, fuel from the air charge, lambda feedback.

- Throttle: the inverse static model of the engine, the throttle that holds, in steady state, the
  manifold pressure at which the engine gives the request; the delivered torque follows through the
  manifold's filling dynamics. The ignition retards the torque down to the request (fast torque
  reduction); in speed control a torque reserve is held (idle speed control, Eriksson & Nielsen 2014).
- Fuel: feed-forward from the speed-density air-charge estimate (a manifold-pressure sensor and the
  engine's own eta_vol map, so the estimate is exact), m_des = m_ac / (A/F)_s (1 + w K_p e + z), e the
  measured lambda - 1, dz/dt = w K_i e with w in [0, 1] the closed-loop weight below.
- Transient fuel compensation (Aquino 1981), the inverse x-tau model scaled by a gain c in [0, 1]:
  m_fi = max(0, (m_des - c m_film / tau) / (1 - c X)). c = 1 cancels the film (lambda stays 1 unless the
  injection would have to go negative), c = 0 leaves it uncompensated; in between lambda leaves 1 on
  tip-in (lean) and tip-out (rich) by (1 - c) of the uncompensated excursion, to first order.
- Lambda sensor: transport delay as a first-order Pade approximation, exp(-s T) ~ (1 - sT/2) / (1 + sT/2)
  (one state: dz/dt = 2 / T (u - z), y = 2 z - u; exact in phase to first order, unit gain at all
  frequencies), then a first-order sensor lag. The sensor reads inside its range.
- Closed loop only on a plausible reading: the feedback fades out linearly as the reading leaves 1 by
  the control window (after a fuel cut the sensor reads air; the ECU then runs on its feed-forward and
  the integral holds).
- Fuel cut on overrun: the share of firing cylinders falls linearly from 1 to 0 as the indicated torque
  request falls from the cut band to zero; feedback acts in proportion to it (frozen on cut).
"""

import numba as nb

from ..layout import X_FILM, X_LAMBDA_DELAY, X_LAMBDA_SENSOR, X_P_IM, X_Z_LAMBDA
from ..physics.engine import (
    cylinder_air_flow,
    engine_losses,
    indicated_torque,
    manifold_pressure_rate,
    steady_pressure_for,
    throttle_air_flow,
    throttle_for_pressure,
)
from ..physics.fuel_film import film_flows


@nb.njit(cache=True, error_model="numpy")
def throttle_command(torque_request, speed, e):
    """Throttle u in [0, 1] for the brake torque request [N m] at engine speed [rad/s]."""
    return throttle_for_pressure(steady_pressure_for(torque_request, speed, e), speed, e)


@nb.njit(cache=True, error_model="numpy")
def firing_share(indicated_request, e):
    """Share of firing cylinders [0, 1]: fuel cut when the indicated torque request [N m] is not positive."""
    return min(max(indicated_request / e.fuel_cut_band_nm, 0.0), 1.0)


@nb.njit(cache=True, error_model="numpy")
def compensated_injection(desired, film_mass, e):
    """Injected fuel [kg/s] for the fuel the cylinders should get [kg/s], given the wall film [kg]."""
    c = e.film_compensation
    x_f = e.film_fraction
    return max((desired - c * film_mass / e.film_time_constant_s) / (1.0 - c * x_f), 0.0)


@nb.njit(cache=True, error_model="numpy")
def injected_fuel(air_flow, share, trim, film_mass, e):
    """The fuel path for the cylinder air flow [kg/s], the share of firing cylinders [-] and the fuel
    trim [-]: (injected m_fi, into the cylinders m_fc, dm_film/dt) [kg/s]."""
    m_fi = compensated_injection(share * air_flow / e.stoichiometric_air_fuel_ratio * trim, film_mass, e)
    m_fc, dfilm = film_flows(m_fi, film_mass, e.film_fraction, e.film_time_constant_s)
    return m_fi, m_fc, dfilm


@nb.njit(cache=True, error_model="numpy")
def exhaust_lambda(air_flow, fuel_flow, e):
    """Air/fuel equivalence ratio of the exhaust (eq. 2.23-2.24), capped at the sensor's lean limit [-]."""
    lam_max = e.lambda_sensor_range[1]
    stoich_fuel = e.stoichiometric_air_fuel_ratio * fuel_flow
    if stoich_fuel * lam_max <= air_flow:
        return lam_max
    return air_flow / stoich_fuel


@nb.njit(cache=True, error_model="numpy", inline="always")
def engine_rates(x, throttle, share, speed, running, e, dxdt):
    """Rates of the manifold, the fuel film, the lambda sensor and the lambda controller into dxdt;
    returns (cylinder air m_ac, injected fuel m_fi, fuel into the cylinders m_fc [kg/s], lambda [-]).

    A stopped engine draws no air (the manifold fills to ambient through the closed throttle) and its
    film, sensor and controller hold."""
    p_im = x[X_P_IM]
    m_at = throttle_air_flow(throttle, p_im, e)
    if not running:
        dxdt[X_P_IM] = manifold_pressure_rate(m_at, 0.0, e)
        dxdt[X_FILM] = 0.0
        dxdt[X_LAMBDA_DELAY] = 0.0
        dxdt[X_LAMBDA_SENSOR] = 0.0
        dxdt[X_Z_LAMBDA] = 0.0
        return 0.0, 0.0, 0.0, 1.0
    m_ac = cylinder_air_flow(p_im, speed, e)
    dxdt[X_P_IM] = manifold_pressure_rate(m_at, m_ac, e)
    error = x[X_LAMBDA_SENSOR] - 1.0
    closed_loop = share * max(1.0 - abs(error) / e.lambda_control_window, 0.0)
    trim = max(1.0 + closed_loop * e.lambda_control_kp * error + x[X_Z_LAMBDA], 0.0)
    m_fi, m_fc, dfilm = injected_fuel(m_ac, share, trim, x[X_FILM], e)
    dxdt[X_FILM] = dfilm
    lam = exhaust_lambda(m_ac, m_fc, e)
    reading = max(lam, e.lambda_sensor_range[0])
    delay = e.lambda_sensor_delay_s
    dxdt[X_LAMBDA_DELAY] = 2.0 / delay * (reading - x[X_LAMBDA_DELAY])
    delayed = 2.0 * x[X_LAMBDA_DELAY] - reading
    dxdt[X_LAMBDA_SENSOR] = (delayed - x[X_LAMBDA_SENSOR]) / e.lambda_sensor_time_constant_s
    dxdt[X_Z_LAMBDA] = closed_loop * e.lambda_control_ki_per_s * error
    return m_ac, m_fi, m_fc, lam


@nb.njit(cache=True, error_model="numpy", inline="always")
def engine_unit(x, torque_request, air_request, speed, running, e, dxdt):
    """The engine under its control unit for a brake torque request [N m], the throttle opened for
    max(request, air_request) [N m] (a torque reserve): MVEM rates into dxdt; returns (brake torque
    [N m], throttle [-], firing share [-], m_ac, m_fi, m_fc [kg/s], lambda [-], friction + pumping [N m])."""
    if not running:
        m_ac, m_fi, m_fc, lam = engine_rates(x, 0.0, 0.0, speed, False, e, dxdt)
        return 0.0, 0.0, 0.0, m_ac, m_fi, m_fc, lam, 0.0
    losses = engine_losses(x[X_P_IM], speed, e)
    throttle = throttle_command(max(torque_request, air_request), speed, e)
    share = firing_share(torque_request + losses, e)
    m_ac, m_fi, m_fc, lam = engine_rates(x, throttle, share, speed, True, e, dxdt)
    torque = indicated_torque(torque_request + losses, m_fc, m_ac, speed, e) - losses
    return torque, throttle, share, m_ac, m_fi, m_fc, lam, losses


@nb.njit(cache=True, error_model="numpy")
def available_torque(x, speed, e):
    """Brake torque [N m] the engine gives now with every cylinder firing and best ignition: the fuel
    arriving from the injectors and the film for the present air charge, minus friction and pumping."""
    m_ac = cylinder_air_flow(x[X_P_IM], speed, e)
    _, m_fc, _ = injected_fuel(m_ac, 1.0, max(1.0 + x[X_Z_LAMBDA], 0.0), x[X_FILM], e)
    losses = engine_losses(x[X_P_IM], speed, e)
    return indicated_torque(1e9, m_fc, m_ac, speed, e) - losses
