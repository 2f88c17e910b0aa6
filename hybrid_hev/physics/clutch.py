"""Dry clutch, thesis 2.2.2: slipping torque (2.8) and dissipated power (2.9)."""

import numba as nb


@nb.njit(cache=True, error_model="numpy")
def slipping_torque(slip_speed, capacity):
    """T_cl = sgn(w_ICE - w_in) T_capacity [N m] (eq. 2.8 with the actuator's capacity).

    The simulator passes the slip phase's direction (+1 or -1) rather than the instantaneous slip,
    so that the flow inside a slip phase is smooth; a reversal of the slip is an event.
    """
    if slip_speed > 0.0:
        return capacity
    if slip_speed < 0.0:
        return -capacity
    return 0.0


@nb.njit(cache=True, error_model="numpy")
def engagement_capacity(torque_request, slip_speed, kiss_torque, max_torque, engine_available):
    """Capacity the actuator clamps while slipping [N m]: the kiss-point torque plus the part of the
    requested clutch torque [N m] that a clutch slipping in this direction can pass (sgn(slip) T_req > 0),
    never more than T_fmax (Table 2.1). While the engine drives the slip (slip > 0) the clamp also stays
    below the torque the engine has available [N m], so that it is not dragged below its speed (stall
    protection), opening below the kiss point when the engine has less. Only the sign of ``slip_speed``
    matters. With kiss_torque >= T_fmax this is eq. 2.8's
    constant T_fmax."""
    passable = torque_request if slip_speed >= 0.0 else -torque_request
    c = kiss_torque + (passable if passable > 0.0 else 0.0)
    if slip_speed > 0.0 and c > engine_available:
        c = max(engine_available, 0.0)
    return c if c < max_torque else max_torque


@nb.njit(cache=True, error_model="numpy")
def dissipated_power(clutch_torque, slip_speed):
    """P_cl = T_cl (w_ICE - w_in) [W] (eq. 2.9); non-negative while slipping."""
    return clutch_torque * slip_speed
