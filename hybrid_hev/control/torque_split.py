"""Supervisor torque split per powertrain mode (thesis Table 2.3 and 2.6.1.1).

Input-shaft torque demand T_req is shared between the ICE (through the clutch) and the EM (on the
input shaft) as the mode prescribes. The hybrid mode is split by ECMS (``control.ecms``).
"""

import numba as nb

from ..layout import (MODE_BRAKING, MODE_CHARGING, MODE_COASTING, MODE_ELECTRIC, MODE_ICE,
                      MODE_STANDSTILL_CHARGING)


@nb.njit(cache=True, error_model="numpy")
def split_torque(mode, t_req, t_em_max, t_charge, t_ice_cap):
    """(ICE torque request, EM torque request) [N m] at the input shaft for mode and demand T_req
    (every mode but hybrid). The charging modes keep the engine's share within t_ice_cap [N m] (what a
    locked clutch holds with a margin), the EM taking the rest."""
    if mode == MODE_ELECTRIC:
        return 0.0, t_req
    if mode == MODE_ICE:
        return t_req, 0.0
    if mode == MODE_CHARGING:
        return _within_cap(t_req + t_charge, -t_charge, t_ice_cap)
    if mode == MODE_STANDSTILL_CHARGING:
        return _within_cap(t_charge, -t_charge, t_ice_cap)
    if mode == MODE_BRAKING:
        return 0.0, max(t_req, -t_em_max)
    if mode == MODE_COASTING:
        return 0.0, min(t_req, 0.0)
    return 0.0, 0.0


@nb.njit(cache=True, error_model="numpy")
def _within_cap(t_ice, t_em, t_ice_cap):
    """The split with the engine's share above t_ice_cap moved to the EM [N m]."""
    if t_ice > t_ice_cap:
        return t_ice_cap, t_em + (t_ice - t_ice_cap)
    return t_ice, t_em
