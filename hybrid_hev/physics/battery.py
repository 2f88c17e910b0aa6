"""Battery, thesis 2.4: SOC by coulomb counting (2.16), voltage U_max f(SOC) (2.17), internal resistance."""

import math

import numba as nb

from .tables import interp_linear_short


@nb.njit(cache=True, error_model="numpy")
def open_circuit_voltage(soc, max_voltage, ocv_soc, ocv_factor):
    """U_oc = U_max f(SOC) [V] (eq. 2.17 with EM_cmd = 1)."""
    return max_voltage * interp_linear_short(ocv_soc, ocv_factor, soc)


@nb.njit(cache=True, error_model="numpy")
def current_for_power(power, u_oc, resistance):
    """Battery current [A], discharge positive, that delivers terminal power [W]:
    U_oc i - R i^2 = P. Above the deliverable maximum U_oc^2 / 4R it saturates there."""
    if resistance <= 0.0:
        return power / u_oc
    disc = u_oc * u_oc - 4.0 * resistance * power
    if disc < 0.0:
        disc = 0.0
    return (u_oc - math.sqrt(disc)) / (2.0 * resistance)
