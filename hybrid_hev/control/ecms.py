"""Equivalent consumption minimisation in the hybrid mode, thesis 2.6.1.2 (eq. 2.18-2.20).

At each instant the input-shaft torque demand T_req is split into ICE torque T_ICE and EM torque
T_em = T_req - T_ICE so as to minimise the Hamiltonian H = P_fuel + lambda P_ech, with lambda constant
(eq. 2.20). Both powers come from the model's own equations:

- P_fuel = (T_ICE + T_0) w / eta: the steady fuel power of the mean value engine at lambda = 1,
  linear in T_ICE (``physics.engine.steady_fuel_line`` gives T_0 and eta; the split needs only eta);
- P_ech = U_oc i_b with U_oc i_b - R_b i_b^2 = P_el and P_el = T_em w + R_em (T_em / k_t)^2 (steady
  current): convex and increasing in T_em.

H is convex along the feasible split. Its stationary point has a closed form: with a = 2 R_em / k_t^2
and s = w + a T_em (dP_el/dT_em), dH/dT_ICE = 0 reads U_oc s = c sqrt(U_oc^2 - 4 R_b P_el) with
c = w / (lambda eta), and P_el = (s^2 - w^2) / (2 a), so that

    s = c sqrt((a U_oc^2 + 2 R_b w^2) / (a U_oc^2 + 2 R_b c^2)),    T_em = (s - w) / a.

The split is that point clipped to the engine's, the EM's and the battery's limits: exact, and smooth
in the state wherever no limit binds.
"""

import math

import numba as nb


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
def ecms_split(t_req, w, lam, t_ice_min, t_ice_max, t_em_min, t_em_max, eta, resistance, torque_constant,
               u_oc, r_bat):
    """(T_ICE, T_em) [N m] minimising H at input-shaft speed w with both torques within their limits.

    When the demand is beyond what both can give, the ICE takes its bound and the EM the rest
    (clipped by the caller's current limit)."""
    lo = max(t_ice_min, t_req - t_em_max)
    hi = min(t_ice_max, t_req - t_em_min)
    if lo >= hi:
        t_ice = t_ice_max if t_req > 0.0 else t_ice_min
        return t_ice, t_req - t_ice
    t_ice = min(max(t_req - stationary_em_torque(w, lam * eta, resistance, torque_constant, u_oc, r_bat), lo), hi)
    return t_ice, t_req - t_ice


@nb.njit(cache=True, error_model="numpy")
def stationary_em_torque(w, lam_eta, resistance, torque_constant, u_oc, r_bat):
    """EM torque [N m] at which lambda dP_ech/dT_em equals the fuel slope w / eta at speed w [rad/s]
    (lam_eta = lambda eta); without copper loss, the limit of the same condition as a -> 0."""
    c = w / lam_eta
    a = 2.0 * resistance / (torque_constant * torque_constant)
    r = max(r_bat, 0.0)
    if a > 0.0:
        s = c * math.sqrt((a * u_oc * u_oc + 2.0 * r * w * w) / (a * u_oc * u_oc + 2.0 * r * c * c))
        return (s - w) / a
    if r > 0.0:  # U_oc w = c sqrt(U_oc^2 - 4 R_b w T_em), w / c = lambda eta; flat at w = 0
        return u_oc * u_oc * (1.0 - lam_eta * lam_eta) / (4.0 * r * w) if w != 0.0 else 0.0
    # lossless: H is linear in the split, dH/dT_ICE = lambda (c - w); the EM takes all it can or nothing
    return math.inf if c > w else (-math.inf if c < w else 0.0)
