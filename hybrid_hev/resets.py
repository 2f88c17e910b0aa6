"""Reset maps applied when an edge fires: momentum-conserving couplings, engine start and stop,
shift bookkeeping. Each reset changes ``sim.x``/``sim.q`` and logs the energy it removes.

Couplings conserve angular momentum at the input-shaft reference: a body reflected through a gear
ratio i enters with inertia J/i^2 and speed i w. The kinetic energy lost is logged (lock-up loss,
synchronizer loss).
"""

from __future__ import annotations

import math

from .layout import (A_T_CLUTCH, CLUTCH_LOCKED, D_CLUTCH, D_EM_SYNC, D_GEAR, D_HELD, D_ICE_ON, D_SHIFT_TARGET,
                     Q_PENDING_SINCE, Q_SHIFT_END, Q_SLIP_REVERSED_AT, Q_SLIP_SIGN, X_FILM, X_HC_ENGINE_OUT,
                     X_HC_TAILPIPE, X_LAMBDA_DELAY, X_LAMBDA_SENSOR, X_P_IM, X_W_E, X_W_EM, X_W_IN, X_W_T, X_W_W,
                     X_Z_DRIVER, X_Z_ENGINE)
from .physics.driveline import coupled_speed


def _input_group(sim, engine: bool, em: bool, output: bool) -> float:
    """Inertia [kg m2] at the input shaft of the bodies rigidly joined to it (chosen parts)."""
    p, d = sim.p, sim.d
    j = p.clutch_inertia_kgm2 + p.gearbox_input_inertia_kgm2
    if engine and d[D_CLUTCH] == CLUTCH_LOCKED:
        j += p.engine_inertia_kgm2
    if em and d[D_EM_SYNC]:
        j += p.machine_inertia_kgm2
    gear = d[D_GEAR]
    if output and gear > 0:
        j += p.gearbox_output_body_inertias_kgm2[gear] / p.gearbox_ratios[gear] ** 2
    return j


def _set_input_speed(sim, w: float) -> None:
    """Give every body joined to the input shaft the input-shaft speed w [rad/s]."""
    x, d = sim.x, sim.d
    x[X_W_IN] = w
    if d[D_CLUTCH] == CLUTCH_LOCKED:
        x[X_W_E] = w
    if d[D_EM_SYNC]:
        x[X_W_EM] = w
    if d[D_GEAR] > 0:
        x[X_W_T] = w / sim.p.gearbox_ratios[d[D_GEAR]]


def lock_clutch(sim) -> None:
    """Clutch lock-up (d already says locked): engine and input group take their common speed."""
    j_e = sim.p.engine_inertia_kgm2
    j_rest = _input_group(sim, engine=False, em=True, output=True)
    w, loss = coupled_speed(j_e, sim.x[X_W_E], j_rest, sim.x[X_W_IN], 1.0)
    _set_input_speed(sim, w)
    sim.x[X_Z_ENGINE] = 0.0
    sim.add_loss("lockup", loss)


def engage_gear(sim) -> None:
    """Synchronizer engages the gear in d: input group and output shaft take their common speed."""
    p, d, x = sim.p, sim.d, sim.x
    gear = d[D_GEAR]
    ratio = p.gearbox_ratios[gear]
    j_out = p.gearbox_output_body_inertias_kgm2[gear]
    j_in = _input_group(sim, engine=True, em=True, output=False)
    w_t, loss = coupled_speed(j_in, x[X_W_IN], j_out, x[X_W_T], ratio)
    # the gear's own wheel inertia joins the output shaft at its speed: energy it brings in
    loss -= 0.5 * p.gearbox_gear_inertias_kgm2[gear] * x[X_W_T] ** 2
    _set_input_speed(sim, ratio * w_t)
    sim.add_loss("synchronizer", loss)


def engage_em(sim) -> None:
    """Synchronizer 1 engages the EM (d already says engaged): rotor joins the input group."""
    p, x = sim.p, sim.x
    j_em = p.machine_inertia_kgm2
    j_rest = _input_group(sim, engine=True, em=False, output=True)
    w, loss = coupled_speed(j_em, x[X_W_EM], j_rest, x[X_W_IN], 1.0)
    _set_input_speed(sim, w)
    sim.add_loss("synchronizer", loss)


def crank(p, x) -> None:
    """The starter brings the engine to idle with the throttle closed: cranking pumps the manifold down
    to the closed-throttle pressure at idle; the lambda sensor starts at its stoichiometric reading."""
    x[X_W_E] = p.engine_idle_speed_rad_s
    x[X_Z_ENGINE] = 0.0
    x[X_P_IM] = p.engine_cranking_manifold_pressure_pa
    x[X_LAMBDA_DELAY] = 1.0
    x[X_LAMBDA_SENSOR] = 1.0


def start_engine(sim) -> None:
    """The starter brings the engine to idle; its energy is logged as starter work."""
    crank(sim.p, sim.x)
    sim.add_loss("starter", -0.5 * sim.p.engine_inertia_kgm2 * sim.x[X_W_E] ** 2)


def stop_engine(sim) -> None:
    """Fuel and ignition off: the engine runs down; its kinetic energy is lost. The air pumped through
    the ports in the run-down evaporates the wall film: its fuel leaves unburnt as HC, which a lit-off
    catalyst oxidizes in the excess air (its efficiency at the lean end of the tables)."""
    p, x = sim.p, sim.x
    sim.add_loss("engine_stop", 0.5 * p.engine_inertia_kgm2 * x[X_W_E] ** 2)
    x[X_W_E] = 0.0
    x[X_Z_ENGINE] = 0.0
    purged = x[X_FILM]
    x[X_FILM] = 0.0
    x[X_HC_ENGINE_OUT] += purged
    if sim.t > p.catalyst_light_off_time_s:
        purged *= 1.0 - p.catalyst_run_down_hc_efficiency
    x[X_HC_TAILPIPE] += purged


def hold_car(sim) -> None:
    """The brakes hold the car: the remaining crawl speed is braked away; the driver's integral resets."""
    p, x = sim.p, sim.x
    sim.add_loss("brake_hold", 0.5 * p.vehicle_equivalent_inertia_kgm2 * x[X_W_W] ** 2)
    x[X_W_W] = 0.0
    x[X_Z_DRIVER] = 0.0
    sim.d[D_HELD] = 1


def release_car(sim) -> None:
    sim.d[D_HELD] = 0


def begin_slip(sim) -> None:
    """Remember the direction of slip (d already says slipping); a lock-up guard waits for it to
    reverse. From (nearly) zero slip the direction is that of the slip acceleration."""
    slip = sim.x[X_W_E] - sim.x[X_W_IN]
    if abs(slip) < sim.p.clutch_actuation_lock_slip_rad_s * 1e-3:
        sim.q[Q_SLIP_SIGN] = 1.0  # try the engine-driving direction: keep it if the slip then grows
        dxdt = sim.evaluate()[0]
        slip = dxdt[X_W_E] - dxdt[X_W_IN]
    sim.q[Q_SLIP_SIGN] = 1.0 if slip >= 0.0 else -1.0
    sim.q[Q_SLIP_REVERSED_AT] = -math.inf


def break_away(sim) -> None:
    """Locked clutch breaks away (d already says slipping): slip starts in the direction of the torque
    the clutch could not hold."""
    d_locked = sim.d.copy()
    d_locked[D_CLUTCH] = CLUTCH_LOCKED
    aux = sim.outputs(d_locked)
    sim.q[Q_SLIP_SIGN] = math.copysign(1.0, aux[A_T_CLUTCH])
    sim.q[Q_SLIP_REVERSED_AT] = -math.inf


def reverse_slip(sim) -> None:
    sim.q[Q_SLIP_SIGN] = -sim.q[Q_SLIP_SIGN]
    sim.q[Q_SLIP_REVERSED_AT] = sim.t


def await_engagement(sim) -> None:
    """The clutch waits open for the engine to match speeds: start the synchronization timer and, if
    the slip is clear of the lock band, remember its side so that speeds passing each other are one
    crossing. Inside the band (e.g. just released at matched speeds) the crossing stays unarmed."""
    sim.q[Q_PENDING_SINCE] = sim.t
    arm_speed_matching(sim)


def arm_speed_matching(sim) -> None:
    """Remember the side of a slip that is clear of the lock band (sign 0: inside the band)."""
    slip = sim.x[X_W_E] - sim.x[X_W_IN]
    sim.q[Q_SLIP_SIGN] = 0.0 if abs(slip) <= sim.p.clutch_actuation_lock_slip_rad_s else math.copysign(1.0, slip)


def select_neutral(sim, gear_before: int) -> None:
    """The gear disengages: its wheel inertia (J_gear of eq. 2.2) leaves the output shaft, with the
    kinetic energy it carried."""
    j_gear = sim.p.gearbox_gear_inertias_kgm2[gear_before]
    sim.add_loss("synchronizer", 0.5 * j_gear * sim.x[X_W_T] ** 2)


def neutral_at_standstill(sim) -> None:
    """Gear 1 out while the car is held."""
    select_neutral(sim, 1)


def begin_shift(source: int, target: int):
    def reset(sim) -> None:
        select_neutral(sim, source)
        sim.d[D_SHIFT_TARGET] = target
        sim.q[Q_SHIFT_END] = sim.t + sim.p.gearbox_shift_time_s
    reset.__name__ = f"begin_shift_{source}_{target}"
    reset.__doc__ = f"Gearbox from gear {source} to neutral; synchronize gear {target} for the shift time."
    return reset


def complete_shift(sim) -> None:
    """The synchronizer engages the target gear (d already says so)."""
    sim.d[D_SHIFT_TARGET] = 0
    engage_gear(sim)
    await_engagement(sim)


def apply_engine_pattern(sim, ice_on: bool) -> None:
    """Start or stop the engine so that it matches the entered mode's pattern."""
    before = sim.x.copy()
    if ice_on and not sim.d[D_ICE_ON]:
        sim.d[D_ICE_ON] = 1
        start_engine(sim)
        sim.log_point("engine_start", before)
    elif not ice_on and sim.d[D_ICE_ON]:
        sim.d[D_ICE_ON] = 0
        stop_engine(sim)
        sim.log_point("engine_stop", before)
