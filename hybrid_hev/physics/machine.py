"""Electric machine, thesis 2.4: T_em = k_t i_em (2.14), L di/dt = U - R i - k_em w (2.15)."""

import numba as nb


@nb.njit(cache=True, error_model="numpy")
def current_limit(speed, max_current, max_power, torque_constant):
    """Largest current magnitude [A] allowed by the current and power limits at speed [rad/s]."""
    w = abs(speed)
    if w * torque_constant * max_current > max_power:
        return max_power / (w * torque_constant)
    return max_current


@nb.njit(cache=True, error_model="numpy")
def current_controller_voltage(i_ref, i, speed, resistance, inductance, back_emf, bandwidth, u_available):
    """Inverter voltage [V]: back-EMF and resistive feed-forward plus proportional current feedback,
    giving a first-order current response with the loop bandwidth [rad/s]; clipped to the battery."""
    u = back_emf * speed + resistance * i_ref + inductance * bandwidth * (i_ref - i)
    if u > u_available:
        return u_available
    if u < -u_available:
        return -u_available
    return u


@nb.njit(cache=True, error_model="numpy")
def current_derivative(u, i, speed, resistance, inductance, back_emf):
    """di/dt [A/s] from eq. 2.15."""
    return (u - resistance * i - back_emf * speed) / inductance
