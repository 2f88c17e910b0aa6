"""Flexible driveline, thesis 2.3: propeller shaft (2.11), final drive (2.12), drive shaft (2.13).

The thesis writes the propeller-shaft twist between gearbox output and final drive; with a final-drive
ratio the consistent form (Eriksson & Nielsen 2014, ch. 8) twists the propeller shaft between the
gearbox output and the final-drive pinion, which turns i_f times faster than the final-drive output.
"""

import numba as nb


@nb.njit(cache=True, error_model="numpy")
def shaft_torque(stiffness, damping, twist, twist_rate):
    """T = k theta + c d(theta)/dt [N m] (eq. 2.11 and 2.13)."""
    return stiffness * twist + damping * twist_rate


@nb.njit(cache=True, error_model="numpy")
def coupled_speed(inertia_a, speed_a, inertia_b, speed_b, ratio):
    """Common speed of body b after a momentum-conserving coupling with body a through a ratio.

    Body a turns at ``ratio`` times body b once coupled. Returns (speed of b [rad/s], kinetic energy lost [J]).
    """
    j_total = inertia_b + ratio * ratio * inertia_a
    w_b = (inertia_b * speed_b + ratio * inertia_a * speed_a) / j_total
    before = 0.5 * inertia_a * speed_a * speed_a + 0.5 * inertia_b * speed_b * speed_b
    after = 0.5 * j_total * w_b * w_b
    return w_b, before - after
