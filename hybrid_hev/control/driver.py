"""Driver model, thesis 2.5: a PI controller on the speed error with back-calculation anti-windup.

The driver's output is a demanded acceleration; the supervisor turns it into throttle, EM command and
brake according to the powertrain mode (one PI on the shared speed error is what the thesis's two PI
controllers on the same error amount to). With a preview time the driver also anticipates the cycle:
the feed-forward is the mean slope of the reference over the next preview interval, which keeps the
demand continuous where the sampled cycle has kinks.
"""

import numba as nb


@nb.njit(cache=True, error_model="numpy")
def demanded_acceleration(v_ref, v_ahead, preview_time, v, integral, gain):
    """a_cmd = (v_ref(t + tau) - v_ref(t)) / tau + K_p (v_ref - v) + integral [m/s^2]."""
    a = gain * (v_ref - v) + integral
    if preview_time > 0.0:
        a += (v_ahead - v_ref) / preview_time
    return a


@nb.njit(cache=True, error_model="numpy")
def integral_rate(v_ref, v, integral, gain, limit, antiwindup_time, frozen):
    """d(integral)/dt = K_i (v_ref - v) - (integral - clip(integral, -limit, limit)) / T_aw [m/s^3]:
    back-calculation anti-windup, continuous in the state; zero while frozen (a discrete condition)."""
    if frozen:
        return 0.0
    excess = integral - min(max(integral, -limit), limit)
    return gain * (v_ref - v) - excess / antiwindup_time
