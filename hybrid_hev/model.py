"""The continuous flow of the powertrain in every location, compiled.

``evaluate`` is the hot path: for the discrete state ``d`` (mode, clutch substate, gear, ...) it
computes the state derivative, the guard signals and the auxiliary trace outputs. It touches no Python
object: parameters arrive as a numpy record (:mod:`hybrid_hev.parameter_record`), the drive cycle as a
(3, n) array.

Rigid bodies: engine (E), gearbox input shaft with clutch disc and, when synchronized, the EM rotor (I),
gearbox output shaft with propeller-shaft inertia (O), final drive (F), wheels with the car's mass (W).
A locked clutch joins E and I, an engaged gear joins I and O (w_in = i_t w_t); joined bodies share one
acceleration from the summed torques over the summed reflected inertias (eq. 2.2-2.7). Two flexible
shafts connect O-F (propeller, 2.11) and F-W (drive shaft, 2.13). Parked (:func:`is_parked`), the flow
holds O, F and the two twists still and leaves their damping out of the losses: the simulation solves
them in closed form there (:mod:`hybrid_hev.parked_driveline`).

Compiled for speed: the package's compiled functions use numba's ``error_model="numpy"`` (a division
by zero gives inf or nan, which the simulation reports as a non-finite state, instead of raising), and
the larger callees of the flow are inlined. The flow allocates nothing, so it is compiled without
numba's reference counting (``_nrt=False``): counting the references to its array arguments, an
atomic increment and decrement of each at every call, took a tenth of a run's time.
"""

import numba as nb

from .control.driver import demanded_acceleration, integral_rate
from .control.ecms import ecms_split
from .control.ecu import available_torque, engine_unit
from .control.engine_speed import speed_control_integral_rate, speed_control_torque
from .control.torque_split import split_torque
from .layout import (A_AIR_FLOW, A_FIRING, A_FUEL_RATE, A_F_BRAKE, A_F_DEMAND, A_I_BAT, A_LAMBDA, A_P_SLIP, A_THROTTLE,
                     A_T_CLUTCH, A_T_DRIVE, A_T_EM, A_T_ICE, A_T_PROP, A_U_EM, A_V_REF, CLUTCH_LOCKED, CLUTCH_SLIPPING,
                     D_CLUTCH, D_EM_SYNC, D_GEAR, D_HELD, D_ICE_ON, D_MODE, D_SHIFT_TARGET, MODE_BRAKING,
                     MODE_CHARGING, MODE_HYBRID, MODE_ICE, MODE_STANDSTILL_CHARGING, N_DYNAMIC, Q_SLIP_SIGN,
                     STRATEGY_ICE, S_ABS_SLIP, S_DEMAND, S_LOCK_MARGIN, S_REF_SPEED, S_SLIP, S_SLIP_DIRECTED, S_SOC,
                     S_SPEED, S_TIME, S_W_E, S_W_IN, S_W_IN_WHEELS, X_CO_ENGINE_OUT, X_CO_TAILPIPE, X_DISTANCE,
                     X_E_BAT_LOSS, X_E_BRAKE, X_E_DAMP, X_E_ECH, X_E_EM_LOSS, X_E_GRADE, X_E_ICE, X_E_RESIST, X_E_SLIP,
                     X_FUEL, X_HC_ENGINE_OUT, X_HC_TAILPIPE, X_I_EM, X_NOX_ENGINE_OUT, X_NOX_TAILPIPE, X_PHI_D,
                     X_PHI_P, X_SOC, X_W_E, X_W_EM, X_W_F, X_W_IN, X_W_T, X_W_W, X_Z_DRIVER, X_Z_ENGINE)
from .physics.battery import current_for_power, open_circuit_voltage
from .physics.clutch import dissipated_power, engagement_capacity, slipping_torque
from .physics.driveline import shaft_torque
from .physics.emissions import species_mass_flows
from .physics.engine import full_load_torque, indicated_torque, motoring_torque, steady_fuel_efficiency
from .physics.machine import current_controller_voltage, current_derivative, current_limit
from .physics.resistance import aerodynamic_force, grade_force, rolling_force
from .physics.tables import cycle_reference


@nb.njit(cache=True, error_model="numpy", inline="always")
def is_parked(d):
    """The car held by the brakes with the gearbox in neutral, no shift under way: the output shaft, the
    propeller shaft, the final drive and the drive shaft then ring as a linear system that no other
    state and no guard reads, and :mod:`hybrid_hev.parked_driveline` advances them in closed form."""
    return d[D_HELD] == 1 and d[D_GEAR] == 0 and d[D_SHIFT_TARGET] == 0


FLARE_SPEED_RAD_S = 30.0  # engine flare above the input shaft when the clutch cannot pass the request
FLARE_RAMP_NM = 20.0      # excess request over which the flare builds up (keeps the flow continuous)


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def evaluate(t, x, d, q, params, cycle, dxdt, sig, aux):
    """Fill dxdt (state derivative), sig (guard signals) and aux (trace outputs) at time t [s];
    ``params`` is :func:`hybrid_hev.parameter_record.parameter_record` of the model's parameters. A
    ``dxdt`` of the dynamic states' length (``N_DYNAMIC``) gets their derivatives alone: the
    quadratures' (the emissions among them) are left out, as the Jacobian and the guard checks need
    none. An empty ``aux`` asks for the guard signals alone: the derivatives and the outputs are then
    left out (the EM's current controller, the battery, the brakes among them), as the guard checks
    inside a step and the event search read nothing else."""
    p = params[0]
    mode = d[D_MODE]
    clutch = d[D_CLUTCH]
    gear = d[D_GEAR]
    shift_target = d[D_SHIFT_TARGET]
    shifting = shift_target > 0
    synced = d[D_EM_SYNC] == 1
    ice_on = d[D_ICE_ON] == 1
    held = d[D_HELD] == 1
    locked = clutch == CLUTCH_LOCKED
    slipping = clutch == CLUTCH_SLIPPING
    in_gear = gear > 0
    parked = is_parked(d)  # the four output-side states held still, their damping left out

    w_e = x[X_W_E]
    w_in = x[X_W_IN]
    w_t = x[X_W_T]
    w_f = x[X_W_F]
    w_w = x[X_W_W]
    w_em = x[X_W_EM]
    i_em = x[X_I_EM]
    soc = x[X_SOC]
    phi_p = x[X_PHI_P]
    phi_d = x[X_PHI_D]
    z_driver = x[X_Z_DRIVER]
    z_engine = x[X_Z_ENGINE]

    e = p.engine_model
    r = p.vehicle_wheel_radius_m
    mass = p.vehicle_mass_kg
    v = w_w * r
    v_ref, angle = cycle_reference(cycle, t)
    v_ahead, _ = cycle_reference(cycle, t + p.driver_preview_time_s)

    # resistances on the car (2.1)
    f_aero = aerodynamic_force(v, p.vehicle_air_density_kgm3, p.vehicle_drag_coefficient, p.vehicle_frontal_area_m2)
    f_roll = rolling_force(v, mass, p.vehicle_gravity_mps2, p.vehicle_rolling_resistance, angle)
    f_grade = grade_force(mass, p.vehicle_gravity_mps2, angle)

    # inertias of the bodies
    ratio = p.gearbox_ratios[gear]
    i_f = p.final_drive_ratio
    j_e = p.engine_inertia_kgm2
    j_in = p.clutch_inertia_kgm2 + p.gearbox_input_inertia_kgm2
    if synced:
        j_in += p.machine_inertia_kgm2
    j_out = p.gearbox_output_body_inertias_kgm2[gear]
    j_car = p.vehicle_equivalent_inertia_kgm2

    # driver (2.5): demanded acceleration -> demanded tractive force with the rotating masses of the
    # driveline down to the input shaft (the clutch substate does not change what the driver asks for)
    j_rot = p.final_drive_inertia_kgm2 + i_f * i_f * j_out
    if in_gear:
        j_rot += (i_f * ratio) ** 2 * j_in
    m_eq = mass + (p.vehicle_wheel_inertia_kgm2 + j_rot) / (r * r)
    a_cmd = demanded_acceleration(v_ref, v_ahead, p.driver_preview_time_s, v, z_driver,
                                  p.driver_speed_gain_per_s)
    f_demand = m_eq * a_cmd + f_aero + f_roll + f_grade
    i_total = ratio * i_f
    t_req = f_demand * r / i_total if in_gear else 0.0
    # anti-jerk active damping on the twist rate between input shaft and wheels
    t_damp = 0.0
    if in_gear and not held:
        t_damp = -p.supervisor_active_damping_nms_per_rad * (w_in / i_total - w_w) / i_total

    # actuator limits
    t_wot = full_load_torque(w_e, p.engine_full_load_speed_rad_s, p.engine_full_load_torque_nm) if ice_on else 0.0
    k_t = p.machine_torque_constant_nm_per_a
    i_max = current_limit(w_em, p.machine_max_current_a, p.machine_max_power_w, k_t)
    i_min = -i_max
    if soc > p.battery_regen_soc_limit:
        i_min *= max(0.0, (1.0 - soc) / (1.0 - p.battery_regen_soc_limit))

    u_oc = open_circuit_voltage(soc, p.battery_max_voltage_v, p.battery_ocv_soc, p.battery_ocv_factor)
    # a locked clutch carries at most T_fmax: where an EM can take the rest, the engine's share stays
    # below split_limit * T_fmax, so that the split never asks the clutch for more than it holds
    t_ice_cap = p.clutch_actuation_split_limit * p.clutch_max_torque_nm
    if mode == MODE_HYBRID:  # ECMS (2.18-2.20) at the input-shaft speed the engine runs at once coupled
        t_wot_in = full_load_torque(w_in, p.engine_full_load_speed_rad_s, p.engine_full_load_torque_nm)
        eta_fuel = steady_fuel_efficiency(w_in, e)
        t_ice_req, t_em_req = ecms_split(t_req, w_in, p.supervisor_ecms_lambda, motoring_torque(w_in, e),
                                         min(t_wot_in, t_ice_cap), k_t * i_min, k_t * i_max, eta_fuel,
                                         p.machine_resistance_ohm, k_t, u_oc, p.battery_internal_resistance_ohm)
    else:
        t_ice_req, t_em_req = split_torque(mode, t_req, k_t * i_max, p.supervisor_charging_torque_nm, t_ice_cap)
    if mode == MODE_STANDSTILL_CHARGING and not locked:
        t_em_req = 0.0

    # anti-jerk damping acts through the EM when it is connected, else through the engine path
    damp_by_em = synced and in_gear
    if not damp_by_em and in_gear:
        t_ice_req += t_damp
    # clutch torque while slipping (2.8) with the actuator's engagement capacity
    slip = w_e - w_in
    t_max = p.clutch_max_torque_nm
    t_cl = 0.0
    t_air_charge = 0.0  # torque the engine's control holds air for, beyond its command (launch)
    if slipping:  # the friction direction is the slip phase's (discrete) direction, see resets.begin_slip
        # stall protection: the clamp stays a margin (the unreserved share of the full-load torque)
        # below the torque the engine gives now; the engine holds the air for the clamp's aim in
        # either direction, so that it can drive as soon as the slip reverses
        direction = q[Q_SLIP_SIGN]
        margin = (1.0 - p.clutch_actuation_engine_reserve) * t_wot
        aim = engagement_capacity(t_ice_req, 1.0, p.clutch_actuation_kiss_torque_nm, t_max, t_wot - margin)
        t_air_charge = aim + margin
        t_available = available_torque(x, w_e, e) if ice_on else 0.0
        capacity = engagement_capacity(t_ice_req, direction, p.clutch_actuation_kiss_torque_nm, t_max,
                                       t_available - margin)
        t_cl = slipping_torque(direction, capacity)
    if (mode == MODE_HYBRID or mode == MODE_CHARGING) and not locked:
        t_em_req = t_req - t_cl  # the EM carries the demand while the clutch engages
    if damp_by_em:
        t_em_req += t_damp

    t_em = k_t * i_em  # the EM's torque (2.14); its current controller and the battery follow the guard signals

    # engine: speed control unless locked to the wheels, then torque control
    t_in_ext = (t_em if synced else 0.0) - p.gearbox_input_damping_nms_per_rad * w_in
    speed_mode = ice_on and not (locked and in_gear)
    w_target = 0.0
    t_cmd = t_ice_req
    if speed_mode:
        if mode == MODE_STANDSTILL_CHARGING:
            w_target = p.engine_charge_speed_rad_s
        elif shifting:
            w_target = max(p.engine_idle_speed_rad_s, p.gearbox_ratios[shift_target] * w_t)
        elif slipping:
            # close the slip from its side (just past the input shaft) so that it reverses and locks;
            # while driving, hold at least the launch speed, and flare above the input shaft when
            # the request exceeds what the clamp can pass (the clutch then slips at capacity)
            direction = q[Q_SLIP_SIGN]
            excess = min(max((direction * t_ice_req + p.clutch_actuation_kiss_torque_nm - t_max)
                             / FLARE_RAMP_NM, 0.0), 1.0)
            w_target = w_in - direction * 2.0 * p.clutch_actuation_lock_slip_rad_s + direction * excess \
                * FLARE_SPEED_RAD_S
            # below the decouple speed the clutch cannot lock: the engine drives the slip either way at
            # its launch speed; above it the engine holds the launch speed while the driver asks for
            # traction, and lets the slip close (for engine braking) as the demand falls to zero
            hold = 0.0
            if in_gear and w_in < p.supervisor_decouple_speed_rad_s:
                hold = 1.0
            elif direction > 0.0:
                hold = min(max(f_demand / p.clutch_actuation_launch_demand_n, 0.0), 1.0)
            w_target += hold * max(p.engine_launch_speed_rad_s - w_target, 0.0)
        elif mode == MODE_HYBRID or mode == MODE_CHARGING or mode == MODE_ICE:
            w_target = max(p.engine_idle_speed_rad_s, w_in)
        else:
            w_target = p.engine_idle_speed_rad_s
        load = t_cl if slipping else (-t_in_ext if locked else 0.0)
        t_cmd = speed_control_torque(w_target, w_e, load, z_engine, p.engine_speed_control_kp_nm_s)

    # engine (mean value model) with its control unit: the throttle opens for the request (plus the
    # reserve under speed control), the torque builds up with the manifold pressure, the ignition trims
    # it down to the request; the torque it would give locked decides whether a locked clutch holds
    air_request = max(t_cmd + p.engine_idle_torque_reserve_nm, t_air_charge) if speed_mode else t_cmd
    t_ice, throttle, share, m_ac, m_fi, m_fc, lam, t_losses = engine_unit(x, t_cmd, air_request, w_e, ice_on, e,
                                                                          dxdt)
    t_ice_locked = t_ice
    if speed_mode:  # same air and fuel, the ignition trimmed to the torque-control request
        t_ice_locked = indicated_torque(t_ice_req + t_losses, m_fc, m_ac, w_e, e) - t_losses

    # rigid groups
    t_p = shaft_torque(p.propeller_shaft_stiffness_nm_per_rad, p.propeller_shaft_damping_nms_per_rad,
                       phi_p, w_t - i_f * w_f)
    t_d = shaft_torque(p.drive_shaft_stiffness_nm_per_rad, p.drive_shaft_damping_nms_per_rad,
                       phi_d, w_f - w_w)
    t_out_ext = -p.gearbox_output_damping_nms_per_rad * w_t - t_p
    a_e = 0.0
    if in_gear:
        j_lock = j_out + ratio * ratio * (j_in + j_e)
        a_lock = (t_out_ext + ratio * (t_in_ext + t_ice_locked)) / j_lock
        t_lock = t_ice_locked - j_e * ratio * a_lock
        if locked:
            a_t = a_lock
            a_in = ratio * a_t
            a_e = a_in
            t_cl = t_lock
        else:
            a_t = (t_out_ext + ratio * (t_in_ext + t_cl)) / (j_out + ratio * ratio * j_in)
            a_in = ratio * a_t
            if ice_on:
                a_e = (t_ice - t_cl) / j_e
    else:
        a_t = t_out_ext / j_out
        a_lock = (t_in_ext + t_ice) / (j_in + j_e)
        t_lock = t_ice - j_e * a_lock
        if locked:
            a_in = a_lock
            a_e = a_in
            t_cl = t_lock
        else:
            a_in = (t_in_ext + t_cl) / j_in
            if ice_on:
                a_e = (t_ice - t_cl) / j_e

    sig[S_TIME] = t
    sig[S_SPEED] = v
    sig[S_SOC] = soc
    sig[S_SLIP] = slip
    sig[S_SLIP_DIRECTED] = slip * q[Q_SLIP_SIGN]
    sig[S_ABS_SLIP] = abs(slip)
    sig[S_LOCK_MARGIN] = t_max - abs(t_lock)
    sig[S_DEMAND] = f_demand
    sig[S_W_IN] = w_in
    sig[S_REF_SPEED] = v_ref
    sig[S_W_E] = w_e
    sig[S_W_IN_WHEELS] = i_total * w_w if in_gear else w_in

    if aux.shape[0] == 0:  # the guard signals alone were asked for
        return

    # EM (2.14-2.15) with its current controller, battery (2.16-2.17)
    i_ref = 0.0
    if synced:
        i_ref = min(max(t_em_req / k_t, i_min), i_max)
    u_em = current_controller_voltage(i_ref, i_em, w_em, p.machine_resistance_ohm, p.machine_inductance_h,
                                      p.machine_back_emf_constant_v_s, p.machine_current_loop_bandwidth_rad_s, u_oc)
    di_em = current_derivative(u_em, i_em, w_em, p.machine_resistance_ohm, p.machine_inductance_h,
                               p.machine_back_emf_constant_v_s)
    i_bat = current_for_power(u_em * i_em, u_oc, p.battery_internal_resistance_ohm)

    # friction brakes take the part of a braking demand the powertrain's own braking does not deliver:
    # F_brake = max(0, -F_demand - max(0, -F_powertrain)), continuous in the demand
    f_brake = 0.0
    if mode == MODE_BRAKING or int(p.strategy_code) == STRATEGY_ICE or held:
        f_powertrain = ((t_em if synced else 0.0) + t_cl) * i_total / r if in_gear else 0.0
        f_brake = min(max(-f_demand - max(-f_powertrain, 0.0), 0.0), p.vehicle_max_brake_force_n)
    a_w = 0.0
    if not held:
        a_w = (t_d - r * (f_aero + f_roll + f_grade + f_brake)) / j_car

    dxdt[X_W_E] = a_e
    dxdt[X_W_IN] = a_in
    dxdt[X_W_T] = a_t
    dxdt[X_W_F] = (i_f * t_p - p.final_drive_damping_nms_per_rad * w_f - t_d) / p.final_drive_inertia_kgm2
    dxdt[X_W_W] = a_w
    dxdt[X_PHI_P] = w_t - i_f * w_f
    dxdt[X_PHI_D] = w_f - w_w
    if parked:
        dxdt[X_W_T] = dxdt[X_W_F] = dxdt[X_PHI_P] = dxdt[X_PHI_D] = 0.0
    if synced:
        dxdt[X_W_EM] = a_in
    else:
        dxdt[X_W_EM] = (t_em - p.machine_drag_nms_per_rad * w_em) / p.machine_inertia_kgm2
    dxdt[X_I_EM] = di_em
    dxdt[X_SOC] = -i_bat / p.battery_capacity_as
    dxdt[X_Z_DRIVER] = integral_rate(v_ref, v, z_driver, p.driver_integral_gain_per_s2,
                                     p.driver_integral_limit_mps2, p.driver_antiwindup_time_s, held or shifting)
    if speed_mode:  # anti-windup against the engine's static limits (its lag is no saturation)
        t_sat = min(max(t_cmd, motoring_torque(w_e, e)), t_wot)
        dxdt[X_Z_ENGINE] = speed_control_integral_rate(w_target, w_e, p.engine_speed_control_ki_nm, t_cmd, t_sat,
                                                       p.engine_speed_control_antiwindup_s)
    else:
        dxdt[X_Z_ENGINE] = 0.0

    p_slip = dissipated_power(t_cl, slip) if slipping else 0.0
    if dxdt.shape[0] > N_DYNAMIC:  # the quadratures, unless the caller asks for the dynamic states only
        # emissions of the firing cylinders (appendix calcemissions), the catalyst converting once lit off
        co_b = nox_b = hc_b = co_a = nox_a = hc_a = 0.0
        if share > 0.0:
            co_b, nox_b, hc_b, co_a, nox_a, hc_a = species_mass_flows(lam, share * (m_ac + m_fc),
                                                                      t > p.catalyst_light_off_time_s,
                                                                      p.emission_model)
        v_moving = 0.0 if held else v
        dxdt[X_FUEL] = m_fi
        dxdt[X_DISTANCE] = v
        dxdt[X_E_SLIP] = p_slip
        dxdt[X_E_BRAKE] = f_brake * v_moving
        dxdt[X_E_RESIST] = (f_aero + f_roll) * v
        dxdt[X_E_GRADE] = f_grade * v
        if parked:
            damp = p.gearbox_input_damping_nms_per_rad * w_in * w_in
        else:
            damp = (p.propeller_shaft_damping_nms_per_rad * (w_t - i_f * w_f) ** 2
                    + p.drive_shaft_damping_nms_per_rad * (w_f - w_w) ** 2
                    + p.gearbox_output_damping_nms_per_rad * w_t * w_t
                    + p.gearbox_input_damping_nms_per_rad * w_in * w_in
                    + p.final_drive_damping_nms_per_rad * w_f * w_f)
        if not synced:
            damp += p.machine_drag_nms_per_rad * w_em * w_em
        dxdt[X_E_DAMP] = damp
        dxdt[X_E_EM_LOSS] = p.machine_resistance_ohm * i_em * i_em
        dxdt[X_E_BAT_LOSS] = p.battery_internal_resistance_ohm * i_bat * i_bat
        dxdt[X_E_ECH] = u_oc * i_bat
        dxdt[X_E_ICE] = t_ice * w_e
        dxdt[X_CO_ENGINE_OUT] = co_b
        dxdt[X_NOX_ENGINE_OUT] = nox_b
        dxdt[X_HC_ENGINE_OUT] = hc_b
        dxdt[X_CO_TAILPIPE] = co_a
        dxdt[X_NOX_TAILPIPE] = nox_a
        dxdt[X_HC_TAILPIPE] = hc_a

    aux[A_T_ICE] = t_ice
    aux[A_T_EM] = t_em
    aux[A_T_CLUTCH] = t_cl
    aux[A_P_SLIP] = p_slip
    aux[A_F_BRAKE] = f_brake
    aux[A_F_DEMAND] = f_demand
    aux[A_V_REF] = v_ref
    aux[A_U_EM] = u_em
    aux[A_I_BAT] = i_bat
    aux[A_THROTTLE] = throttle
    aux[A_T_PROP] = t_p
    aux[A_T_DRIVE] = t_d
    aux[A_FUEL_RATE] = m_fi
    aux[A_AIR_FLOW] = m_ac
    aux[A_LAMBDA] = lam
    aux[A_FIRING] = share
