"""Equivalent consumption minimisation in the hybrid mode, thesis 2.6.1.2 (eq. 2.18-2.20).

At each instant the input-shaft torque demand T_req is split into ICE torque T_ICE and EM torque
T_em = T_req - T_ICE so as to minimise the Hamiltonian H = P_fuel + lambda P_ech, with lambda constant
(eq. 2.20). Both powers come from the model's own equations:

- P_fuel = (T_ICE + T_0) w / eta: the steady fuel power of the mean value engine at lambda = 1,
  linear in T_ICE (``physics.engine.steady_fuel_line`` gives T_0 and eta);
- P_ech = U_oc i_b with U_oc i_b - R_b i_b^2 = P_el and P_el = T_em w + R_em (T_em / k_t)^2 (steady
  current): convex and increasing in T_em.

H is therefore convex along the feasible split, and its minimum is found by bisection on dH/dT_ICE
within the engine's, the EM's and the battery's limits, finished by a secant step (smooth in the state).
"""

import math

import numba as nb

_BISECTIONS = 8  # then one secant step inside the final bracket


@nb.njit(cache=True, error_model="numpy")
def electrochemical_power(t_em, w, resistance, torque_constant, u_oc, r_bat):
    """P_ech [W] drawn from the battery to give EM torque t_em [N m] at speed w [rad/s]."""
    i = t_em / torque_constant
    p_el = t_em * w + resistance * i * i
    if r_bat <= 0.0:
        return p_el
    disc = u_oc * u_oc - 4.0 * r_bat * p_el
    if disc < 0.0:
        disc = 0.0
    return u_oc * (u_oc - math.sqrt(disc)) / (2.0 * r_bat)


@nb.njit(cache=True, error_model="numpy")
def electrochemical_power_slope(t_em, w, resistance, torque_constant, u_oc, r_bat):
    """dP_ech / dT_em [W/(N m)]."""
    dp_el = w + 2.0 * resistance * t_em / (torque_constant * torque_constant)
    if r_bat <= 0.0:
        return dp_el
    i = t_em / torque_constant
    p_el = t_em * w + resistance * i * i
    disc = u_oc * u_oc - 4.0 * r_bat * p_el
    if disc <= 1e-9 * u_oc * u_oc:
        disc = 1e-9 * u_oc * u_oc
    return u_oc / math.sqrt(disc) * dp_el


@nb.njit(cache=True, error_model="numpy")
def hamiltonian(t_ice, t_req, w, lam, t_zero_fuel, eta, resistance, torque_constant, u_oc, r_bat):
    """H = P_fuel + lambda P_ech [W] for the split (t_ice, t_req - t_ice); P_fuel = (t_ice + t_zero_fuel) w / eta."""
    p_fuel = (t_ice + t_zero_fuel) * w / eta
    return p_fuel + lam * electrochemical_power(t_req - t_ice, w, resistance, torque_constant, u_oc, r_bat)


@nb.njit(cache=True, error_model="numpy", inline="always")
def ecms_split(t_req, w, lam, t_ice_min, t_ice_max, t_em_min, t_em_max, t_zero_fuel, eta, resistance,
               torque_constant, u_oc, r_bat):
    """(T_ICE, T_em) [N m] minimising H at input-shaft speed w with both torques within their limits.

    When the demand is beyond what both can give, the ICE takes its bound and the EM the rest
    (clipped by the caller's current limit)."""
    lo = max(t_ice_min, t_req - t_em_max)
    hi = min(t_ice_max, t_req - t_em_min)
    if lo >= hi:
        t_ice = t_ice_max if t_req > 0.0 else t_ice_min
        return t_ice, t_req - t_ice
    fuel_slope = w / eta

    def slope(t_ice):  # dH/dT_ICE, increasing in t_ice
        return fuel_slope - lam * electrochemical_power_slope(t_req - t_ice, w, resistance, torque_constant,
                                                              u_oc, r_bat)

    if slope(lo) >= 0.0:
        return lo, t_req - lo
    if slope(hi) <= 0.0:
        return hi, t_req - hi
    a, b = lo, hi
    for _ in range(_BISECTIONS):
        m = 0.5 * (a + b)
        if slope(m) > 0.0:
            b = m
        else:
            a = m
    sa, sb = slope(a), slope(b)
    t_ice = a - sa * (b - a) / (sb - sa) if sb > sa else 0.5 * (a + b)
    return t_ice, t_req - t_ice
