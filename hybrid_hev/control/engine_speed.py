"""Engine speed controller: idle, synchronisation before the clutch closes, and standstill charging.

T_cmd = T_load + K_p (w_target - w) + z, where T_load is the known load torque (friction is added by
the throttle map). Anti-windup by back-calculation (Astrom & Hagglund 2006): dz/dt = K_i (w_target - w)
+ (T_sat - T_cmd) / T_aw, continuous in the state, so the flow stays smooth when the throttle saturates.
"""

import numba as nb


@nb.njit(cache=True, error_model="numpy")
def speed_control_torque(w_target, w, load_torque, integral, kp):
    """Brake torque the engine is asked for [N m]."""
    return load_torque + kp * (w_target - w) + integral


@nb.njit(cache=True, error_model="numpy")
def speed_control_integral_rate(w_target, w, ki, t_command, t_delivered, antiwindup_time):
    """dz/dt [N m/s] with back-calculation of the saturation t_command -> t_delivered [N m]."""
    return ki * (w_target - w) + (t_delivered - t_command) / antiwindup_time
