"""Wall-wetting fuel film of port injection, the x-tau model (Aquino 1981; Eriksson & Nielsen 2014, ch. 8).

A fraction X of the injected fuel m_fi lands on the port walls and evaporates with time constant tau:

    dm_film/dt = X m_fi - m_film / tau,    m_fc = (1 - X) m_fi + m_film / tau.
"""

import numba as nb


@nb.njit(cache=True, error_model="numpy")
def film_flows(injected, film_mass, fraction, time_constant):
    """(fuel into the cylinders m_fc [kg/s], dm_film/dt [kg/s])."""
    evaporating = film_mass / time_constant
    return (1.0 - fraction) * injected + evaporating, fraction * injected - evaporating
