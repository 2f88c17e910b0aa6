"""Mean value model of a naturally aspirated spark-ignition engine (Eriksson & Nielsen 2014, ch. 7).

Isothermal intake manifold filled through the throttle and emptied by the cylinders:

    dp_im/dt = R T_im / V_im (m_at - m_ac),
    m_at = A(u) p_amb / sqrt(R T_im) Psi(p_im / p_amb)             compressible orifice,
    m_ac = eta_vol(N) p_im V_d w / (4 pi R T_im)                   speed-density cylinder air flow,

with the throttle's effective area A(u) = A_leak + u (C_d pi D^2 / 4 - A_leak), u in [0, 1]. Torque is
the fuel's energy through the indicated efficiency minus friction and pumping,

    T_ICE = T_i - T_fr(N) - V_d (p_amb - p_im) / (4 pi),   T_i <= eta_i Q_lhv m_f,burnt / w,

where m_f,burnt = min(m_fc, m_ac / (A/F)_s) (rich excess fuel does not burn) and the ignition may retard
T_i down to eta_ign,min of that potential. At lambda = 1 without retard T_i = c(N) p_im with
c = eta_i Q_lhv eta_vol V_d / (4 pi R T_im (A/F)_s): the steady state is linear in p_im.
"""

import math

import numba as nb

from .tables import interp_linear

_RAD_S_PER_KRPM = 1000.0 * math.pi / 30.0
_PI_LINEAR = 0.99     # Psi is linear from here to Pi = 1 (finite slope at zero flow; E&N 2014, eq. 7.8)
_MIN_SPEED = 1.0      # [rad/s] below which the cylinder flow does not define a torque


@nb.njit(cache=True, error_model="numpy")
def _gas_rt(e):
    """R T_im [J/kg] of the intake air."""
    return e.gas_constant_j_per_kg_k * e.intake_temperature_k


@nb.njit(cache=True, error_model="numpy")
def friction_torque(speed, displacement, fmep):
    """Friction torque [N m] from fmep = c0 + c1 N + c2 N^2 (N in 1000 rpm; Heywood 1988)."""
    n_krpm = speed / _RAD_S_PER_KRPM
    n_krpm = max(n_krpm, 0.0)
    mep = fmep[0] + fmep[1] * n_krpm + fmep[2] * n_krpm * n_krpm
    return displacement * mep / (4.0 * math.pi)


@nb.njit(cache=True, error_model="numpy")
def pumping_torque(p_im, e):
    """Pumping loss [N m] of the gas exchange, exhaust at ambient pressure: V_d (p_amb - p_im) / (4 pi)."""
    return e.displacement_m3 * (e.ambient_pressure_pa - p_im) / (4.0 * math.pi)


@nb.njit(cache=True, error_model="numpy")
def volumetric_efficiency(speed, e):
    """eta_vol = c0 + c1 N + c2 N^2 [-] (N in 1000 rpm)."""
    n = max(speed, 0.0) / _RAD_S_PER_KRPM
    c = e.volumetric_efficiency
    return c[0] + c[1] * n + c[2] * n * n


@nb.njit(cache=True, error_model="numpy")
def flow_function(pressure_ratio, e):
    """Psi(Pi) of the compressible orifice [-]: choked below the critical ratio, linear near Pi = 1."""
    if pressure_ratio > _PI_LINEAR:
        return e.linear_flow_function * (1.0 - pressure_ratio) / (1.0 - _PI_LINEAR)
    if pressure_ratio <= e.critical_pressure_ratio:
        return e.choked_flow_function
    return _psi(pressure_ratio, e.heat_capacity_ratio)


@nb.njit(cache=True, error_model="numpy")
def _psi(pr, gamma):
    """Subsonic orifice flow function [-] at pressure ratio pr (Heywood 1988, app. C)."""
    return math.sqrt(2.0 * gamma / (gamma - 1.0) * (pr ** (2.0 / gamma) - pr ** ((gamma + 1.0) / gamma)))


def flow_function_constants(gamma: float) -> dict[str, float]:
    """The flow function's break points for the heat capacity ratio gamma, derived once: the critical
    pressure ratio (choked flow below it) [-], Psi there and Psi where it turns linear [-]."""
    critical = (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))
    return {"critical_pressure_ratio": critical, "choked_flow_function": _psi(critical, gamma),
            "linear_flow_function": _psi(_PI_LINEAR, gamma)}


@nb.njit(cache=True, error_model="numpy")
def throttle_area(throttle, e):
    """Effective flow area [m^2] at throttle u in [0, 1]."""
    a_max = e.throttle_discharge_coefficient * math.pi * e.throttle_diameter_m ** 2 / 4.0
    return e.throttle_leak_area_m2 + throttle * (a_max - e.throttle_leak_area_m2)


@nb.njit(cache=True, error_model="numpy")
def throttle_air_flow(throttle, p_im, e):
    """Air mass flow through the throttle [kg/s]."""
    p_amb = e.ambient_pressure_pa
    return throttle_area(throttle, e) * p_amb / math.sqrt(_gas_rt(e)) * flow_function(p_im / p_amb, e)


@nb.njit(cache=True, error_model="numpy")
def cylinder_air_flow(p_im, speed, e):
    """Air mass flow into the cylinders [kg/s] (speed-density)."""
    return volumetric_efficiency(speed, e) * p_im * e.displacement_m3 * max(speed, 0.0) / (4.0 * math.pi
                                                                                                  * _gas_rt(e))


@nb.njit(cache=True, error_model="numpy")
def manifold_pressure_rate(throttle_flow, cylinder_flow, e):
    """dp_im/dt [Pa/s] of the isothermal manifold."""
    return _gas_rt(e) / e.intake_manifold_volume_m3 * (throttle_flow - cylinder_flow)


@nb.njit(cache=True, error_model="numpy")
def torque_per_pressure(speed, e):
    """c(N) [N m/Pa]: indicated torque per manifold pressure at lambda = 1 without ignition retard."""
    return (e.indicated_efficiency * e.fuel_lower_heating_value_j_per_kg * volumetric_efficiency(speed, e)
            * e.displacement_m3 / (4.0 * math.pi * _gas_rt(e) * e.stoichiometric_air_fuel_ratio))


@nb.njit(cache=True, error_model="numpy")
def steady_pressure_for(torque, speed, e):
    """Manifold pressure [Pa] at which the engine gives brake torque [N m] in steady state (lambda = 1)."""
    k = e.displacement_m3 / (4.0 * math.pi)
    t_fr = friction_torque(speed, e.displacement_m3, e.friction_mep_pa)
    return (torque + t_fr + k * e.ambient_pressure_pa) / (torque_per_pressure(speed, e) + k)


@nb.njit(cache=True, error_model="numpy")
def throttle_for_pressure(p_target, speed, e):
    """Inverse static throttle model: throttle u in [0, 1] whose flow holds p_target [Pa] at speed."""
    p_amb = e.ambient_pressure_pa
    psi = flow_function(p_target / p_amb, e)
    if psi <= 0.0:
        return 1.0
    area = cylinder_air_flow(p_target, speed, e) * math.sqrt(_gas_rt(e)) / (p_amb * psi)
    a_max = throttle_area(1.0, e)
    u = (area - e.throttle_leak_area_m2) / (a_max - e.throttle_leak_area_m2)
    return min(max(u, 0.0), 1.0)


@nb.njit(cache=True, error_model="numpy")
def closed_throttle_pressure(speed, e):
    """Manifold pressure [Pa] held by the leak flow of the closed throttle (choked) at speed."""
    m_leak = throttle_air_flow(0.0, 0.0, e)
    per_pa = cylinder_air_flow(1.0, speed, e)
    if per_pa <= 0.0:
        return e.ambient_pressure_pa
    return min(m_leak / per_pa, e.ambient_pressure_pa)


@nb.njit(cache=True, error_model="numpy")
def wide_open_pressure(speed, e):
    """Manifold pressure [Pa] at full throttle in steady state (bisection of m_at = m_ac)."""
    lo, hi = 0.0, e.ambient_pressure_pa
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if throttle_air_flow(1.0, mid, e) > cylinder_air_flow(mid, speed, e):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@nb.njit(cache=True, error_model="numpy")
def steady_torque(p_im, speed, e):
    """Brake torque [N m] in steady state at manifold pressure p_im (lambda = 1, no retard)."""
    return (torque_per_pressure(speed, e) * p_im - friction_torque(speed, e.displacement_m3,
                                                                   e.friction_mep_pa)
            - pumping_torque(p_im, e))


@nb.njit(cache=True, error_model="numpy")
def full_load_torque(speed, wot_speeds, wot_torques):
    """Full-load (wide-open throttle) torque [N m] at engine speed [rad/s], from the derived curve."""
    return interp_linear(wot_speeds, wot_torques, speed)


@nb.njit(cache=True, error_model="numpy")
def steady_fuel_line(speed, e):
    """(T_0, eta_eff): steady fuel power P_fuel = (T_ICE + T_0) w / eta_eff of the engine at lambda = 1
    above fuel cut [N m, -]. Pumping depends on p_im, which grows with torque: eta_eff = eta_i (c + k) / c."""
    t_fr = friction_torque(speed, e.displacement_m3, e.friction_mep_pa)
    return t_fr + e.displacement_m3 / (4.0 * math.pi) * e.ambient_pressure_pa, steady_fuel_efficiency(speed, e)


@nb.njit(cache=True, error_model="numpy")
def steady_fuel_efficiency(speed, e):
    """eta_eff of :func:`steady_fuel_line` [-]: the slope w / eta_eff of the steady fuel power in T_ICE,
    all the ECMS split needs."""
    k = e.displacement_m3 / (4.0 * math.pi)
    c = torque_per_pressure(speed, e)
    return e.indicated_efficiency * (c + k) / c


@nb.njit(cache=True, error_model="numpy")
def engine_losses(p_im, speed, e):
    """Friction plus pumping torque [N m] at manifold pressure p_im [Pa] and engine speed [rad/s]."""
    return friction_torque(speed, e.displacement_m3, e.friction_mep_pa) + pumping_torque(p_im, e)


@nb.njit(cache=True, error_model="numpy")
def motoring_torque(speed, e):
    """Brake torque [N m] on fuel cut with the throttle closed (negative): friction and pumping."""
    return -engine_losses(closed_throttle_pressure(speed, e), speed, e)


@nb.njit(cache=True, error_model="numpy")
def indicated_torque(request_indicated, fuel_to_cylinders, air_to_cylinders, speed, e):
    """Indicated torque [N m]: the burnt fuel's potential, retarded by the ignition towards the request
    but not below eta_ign,min of the potential."""
    burnt = min(fuel_to_cylinders, air_to_cylinders / e.stoichiometric_air_fuel_ratio)
    potential = (e.indicated_efficiency * e.fuel_lower_heating_value_j_per_kg * burnt
                 / max(speed, _MIN_SPEED))
    return min(potential, max(request_indicated, e.ignition_min_efficiency * potential))


@nb.njit(cache=True, error_model="numpy")
def derived_full_load_curve(speeds, e, out):
    """Fill out with the full-load torque [N m] at each speed [rad/s]."""
    for i in range(speeds.shape[0]):
        out[i] = steady_torque(wide_open_pressure(speeds[i], e), speeds[i], e)
