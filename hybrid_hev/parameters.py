"""Vehicle parameters: TOML file -> validated frozen dataclasses -> flat compiled-model tuple.

Every field name carries its unit. Bounds are declared next to the field, so a user's file fails
with a message naming the key, the value and the admissible range.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import tomllib
from collections import namedtuple
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .physics.emissions import catalyst_efficiencies, emission_model
from .physics.engine import closed_throttle_pressure, derived_full_load_curve, flow_function_constants

__all__ = ["ModelParameters", "ParameterError", "VehicleParameters", "load_vehicle", "model_parameters",
           "parameter_paths", "check_parameter_path"]


class ParameterError(ValueError):
    """A vehicle parameter file is malformed or physically impossible."""


def _positive(**kw):
    return field(metadata={"min": 0.0, "strict": True, **kw})


def _nonnegative(**kw):
    return field(metadata={"min": 0.0, "strict": False, **kw})


def _fraction(**kw):
    return field(metadata={"min": 0.0, "max": 1.0, "strict": False, **kw})


def _any(**kw):
    return field(metadata=kw)


@dataclass(frozen=True)
class Vehicle:
    mass_kg: float = _positive()
    wheel_radius_m: float = _positive()
    wheel_inertia_kgm2: float = _positive()
    drag_coefficient: float = _nonnegative()
    frontal_area_m2: float = _positive()
    air_density_kgm3: float = _nonnegative()
    rolling_resistance: float = _nonnegative(max=0.1)
    gravity_mps2: float = _positive()
    max_brake_force_n: float = _positive()
    stop_speed_mps: float = _positive(max=0.5)


@dataclass(frozen=True)
class ClutchSpec:
    max_torque_nm: float = _positive()
    inertia_kgm2: float = _positive()


@dataclass(frozen=True)
class ClutchActuation:
    lock_slip_rad_s: float = _positive()
    kiss_torque_nm: float = _positive()
    sync_timeout_s: float = _nonnegative()
    engine_reserve: float = _positive(max=1.0)
    split_limit: float = _positive(max=1.0)
    launch_demand_n: float = _positive()
    lock_hysteresis: float = _fraction(max=0.5)


@dataclass(frozen=True)
class Gearbox:
    ratios: tuple[float, ...] = _positive(length=5)
    gear_inertias_kgm2: tuple[float, ...] = _nonnegative(length=5)
    output_inertia_kgm2: float = _positive()
    input_inertia_kgm2: float = _positive()
    output_damping_nms_per_rad: float = _nonnegative()
    input_damping_nms_per_rad: float = _nonnegative()
    shift_time_s: float = _positive()
    upshift_kmh: tuple[float, ...] = _nonnegative(length=5)
    downshift_kmh: tuple[float, ...] = _nonnegative(length=5)


@dataclass(frozen=True)
class Shaft:
    stiffness_nm_per_rad: float = _positive()
    damping_nms_per_rad: float = _nonnegative()


@dataclass(frozen=True)
class PropellerShaft(Shaft):
    inertia_kgm2: float = _nonnegative()


@dataclass(frozen=True)
class FinalDrive:
    ratio: float = _positive()
    inertia_kgm2: float = _positive()
    damping_nms_per_rad: float = _nonnegative()


@dataclass(frozen=True)
class Engine:
    inertia_kgm2: float = _positive()
    displacement_m3: float = _positive()
    idle_speed_rpm: float = _positive()
    launch_speed_rpm: float = _positive()
    charge_speed_rpm: float = _positive()
    max_speed_rpm: float = _positive()
    friction_mep_pa: tuple[float, ...] = _nonnegative(length=3)
    indicated_efficiency: float = _positive(max=0.6)
    fuel_lower_heating_value_j_per_kg: float = _positive()
    fuel_density_kg_per_m3: float = _positive()
    stoichiometric_air_fuel_ratio: float = _positive()
    ambient_pressure_pa: float = _positive()
    intake_temperature_k: float = _positive()
    gas_constant_j_per_kg_k: float = _positive()
    heat_capacity_ratio: float = _positive(min=1.0)
    intake_manifold_volume_m3: float = _positive()
    throttle_diameter_m: float = _positive()
    throttle_discharge_coefficient: float = _positive(max=1.0)
    throttle_leak_area_m2: float = _positive()
    volumetric_efficiency: tuple[float, ...] = _any(length=3)
    ignition_min_efficiency: float = _fraction()
    idle_torque_reserve_nm: float = _nonnegative()
    fuel_cut_band_nm: float = _positive()
    film_fraction: float = _fraction(max=0.99)
    film_time_constant_s: float = _positive()
    film_compensation: float = _fraction()
    lambda_sensor_delay_s: float = _positive()
    lambda_sensor_time_constant_s: float = _positive()
    lambda_sensor_range: tuple[float, ...] = _positive(length=2)
    lambda_control_kp: float = _nonnegative()
    lambda_control_ki_per_s: float = _nonnegative()
    lambda_control_window: float = _positive()
    speed_control_kp_nm_s: float = _positive()
    speed_control_ki_nm: float = _nonnegative()
    speed_control_antiwindup_s: float = _positive()


# the [engine] section as the compiled engine functions take it, with the constants derived from it;
# one class at module level, so that numba's on-disk cache finds it again by name in a new process
EngineModel = namedtuple("EngineModel", sorted([f.name for f in dataclasses.fields(Engine)]
                                               + list(flow_function_constants(1.4))))


@dataclass(frozen=True)
class Catalyst:
    light_off_time_s: float = _nonnegative()


@dataclass(frozen=True)
class Machine:
    torque_constant_nm_per_a: float = _positive()
    back_emf_constant_v_s: float = _positive()
    resistance_ohm: float = _positive()
    inductance_h: float = _positive()
    max_current_a: float = _positive()
    max_power_w: float = _positive()
    inertia_kgm2: float = _positive()
    drag_nms_per_rad: float = _nonnegative()
    current_loop_bandwidth_rad_s: float = _positive()


@dataclass(frozen=True)
class Battery:
    max_voltage_v: float = _positive()
    capacity_as: float = _positive()
    internal_resistance_ohm: float = _nonnegative()
    initial_soc: float = _fraction()
    ocv_soc: tuple[float, ...] = _fraction()
    ocv_factor: tuple[float, ...] = _positive(max=1.5)
    regen_soc_limit: float = _fraction()


@dataclass(frozen=True)
class Driver:
    speed_gain_per_s: float = _positive()
    integral_gain_per_s2: float = _nonnegative()
    integral_limit_mps2: float = _nonnegative()
    antiwindup_time_s: float = _positive()
    preview_time_s: float = _nonnegative(max=5.0)


@dataclass(frozen=True)
class Supervisor:
    soc_low: float = _fraction()
    soc_high: float = _fraction()
    soc_hysteresis: float = _fraction(max=0.1)
    ice_only_speed_kmh: float = _positive()
    ice_only_hysteresis_kmh: float = _nonnegative()
    charging_torque_nm: float = _nonnegative()
    couple_speed_rpm: float = _positive()
    decouple_speed_rpm: float = _positive()
    traction_on_n: float = _any()
    traction_off_n: float = _any()
    brake_on_n: float = _any()
    brake_off_n: float = _any()
    active_damping_nms_per_rad: float = _nonnegative()
    ecms_lambda: float = _positive(max=100.0)


@dataclass(frozen=True)
class Clutches:
    hybrid: ClutchSpec
    conventional: ClutchSpec
    actuation: ClutchActuation


@dataclass(frozen=True)
class VehicleParameters:
    """The whole vehicle, as read from one TOML file."""

    vehicle: Vehicle
    clutch: Clutches
    gearbox: Gearbox
    propeller_shaft: PropellerShaft
    final_drive: FinalDrive
    drive_shaft: Shaft
    engine: Engine
    catalyst: Catalyst
    machine: Machine
    battery: Battery
    driver: Driver
    supervisor: Supervisor
    source: str = "bundled:default_vehicle.toml"

    def replace(self, **dotted: float) -> "VehicleParameters":
        """Copy with fields changed by dotted path, e.g. ``replace(**{"battery.initial_soc": 0.4})``.

        Each new value is checked as the loader checks it, and the copy as a whole as a loaded file
        is; the sections not named are shared with ``self`` (they are frozen)."""
        changed = self
        for path, value in dotted.items():
            check_parameter_path(path)
            try:
                changed = _with_value(changed, path.split("."), value, path)
            except ParameterError as err:
                raise ParameterError(f"{self.source}: {err}") from None
        try:
            _check_consistency(changed)
        except ParameterError as err:
            raise ParameterError(f"{self.source}: {err}") from None
        return changed


def _with_value(section, keys: list[str], value: Any, path: str):
    """A copy of the frozen ``section`` with the field at ``keys`` below it (the end of the valid
    parameter path ``path``) set to ``value``, checked as the loader checks it."""
    f = next(f for f in dataclasses.fields(section) if f.name == keys[0])
    if len(keys) > 1:
        value = _with_value(getattr(section, keys[0]), keys[1:], value, path)
    else:
        value = _check_value(path, f, value)
    return dataclasses.replace(section, **{f.name: value})


def parameter_paths() -> list[str]:
    """Every parameter's dotted path, as in the TOML file (``clutch.hybrid.max_torque_nm``, ...)."""
    return list(_parameter_paths())


@functools.cache
def _parameter_paths() -> tuple[str, ...]:
    def walk(cls, prefix: str) -> list[str]:
        out = []
        for f in dataclasses.fields(cls):
            if f.name == "source":
                continue
            name = f"{prefix}{f.name}"
            out += walk(_SECTIONS[f.type], name + ".") if f.type in _SECTIONS else [name]
        return out
    return tuple(walk(VehicleParameters, ""))


def check_parameter_path(path: str) -> str:
    """``path`` if it names a parameter; otherwise a ParameterError naming the closest valid paths."""
    paths = _parameter_paths()
    if path in paths:
        return path
    leaf = path.rpartition(".")[2]
    inside = [p for p in paths if p.startswith(path + ".")]
    # the same key with its unit suffix, or in a subsection (clutch.max_torque -> clutch.hybrid.max_torque_nm)
    close = [p for p in paths if p.split(".")[0] == path.split(".")[0] and p.rsplit(".", 1)[1].startswith(leaf)]
    close = close or difflib.get_close_matches(path, paths, n=2, cutoff=0.75)
    if inside:
        hint = f"; it is a section, its parameters are {', '.join(inside[:4])}{', ...' if len(inside) > 4 else ''}"
    elif close:
        hint = f"; did you mean {' or '.join(repr(p) for p in close[:3])}?"
    else:
        hint = "; parameters are named section.key as in the vehicle TOML file (e.g. supervisor.soc_low)"
    raise ParameterError(f"unknown parameter '{path}'{hint}")


def _check_value(where: str, f: dataclasses.Field, value: Any) -> Any:
    meta = f.metadata
    if f.type == "bool":
        if not isinstance(value, bool):
            raise ParameterError(f"{where}: expected true or false, got {value!r}")
        return value
    is_tuple = f.type.startswith("tuple")
    items = value if is_tuple else [value]
    if is_tuple and not isinstance(value, (list, tuple)):
        raise ParameterError(f"{where}: expected a list of numbers, got {value!r}")
    if is_tuple and "length" in meta and len(value) != meta["length"]:
        raise ParameterError(f"{where}: expected {meta['length']} values, got {len(value)}")
    out = []
    for v in items:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ParameterError(f"{where}: expected a number, got {v!r}")
        v = float(v)
        if not math.isfinite(v):
            raise ParameterError(f"{where}: {v} is not a finite number")
        lo, hi = meta.get("min"), meta.get("max")
        if lo is not None and (v <= lo if meta.get("strict") else v < lo):
            rel = ">" if meta.get("strict") else ">="
            raise ParameterError(f"{where}: {v:g} is not physical; it must be {rel} {lo:g}")
        if hi is not None and v > hi:
            raise ParameterError(f"{where}: {v:g} is not physical; it must be <= {hi:g}")
        out.append(v)
    return tuple(out) if is_tuple else out[0]


def _from_dict(cls, data: Any, where: str):
    if not isinstance(data, dict):
        raise ParameterError(f"[{where}]: expected a table of keys, got {data!r}")
    names = {f.name for f in dataclasses.fields(cls) if f.name != "source"}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ParameterError(f"[{where}]: unknown key '{unknown[0]}'; known keys: {', '.join(sorted(names))}")
    values = {}
    for f in dataclasses.fields(cls):
        if f.name == "source":
            continue
        key = f"{where}.{f.name}"
        if f.name not in data:
            raise ParameterError(f"{key}: missing; add it to the file (see the bundled default_vehicle.toml)")
        if f.type in _SECTIONS:
            values[f.name] = _from_dict(_SECTIONS[f.type], data[f.name], key)
        else:
            values[f.name] = _check_value(key, f, data[f.name])
    return cls(**values)


_SECTIONS = {c.__name__: c for c in (Vehicle, ClutchSpec, ClutchActuation, Gearbox, Shaft, PropellerShaft,
                                     FinalDrive, Engine, Catalyst, Machine, Battery, Driver, Supervisor, Clutches)}


def _check_consistency(p: VehicleParameters) -> None:
    def require(ok: bool, message: str) -> None:
        if not ok:
            raise ParameterError(message)

    g, e, b, s = p.gearbox, p.engine, p.battery, p.supervisor
    require(all(a > c for a, c in zip(g.ratios, g.ratios[1:])), "gearbox.ratios: must decrease from gear 1 to 5")
    require(all(a < c for a, c in zip(g.upshift_kmh, g.upshift_kmh[1:])), "gearbox.upshift_kmh: must increase")
    require(all(d < u for d, u in zip(g.downshift_kmh[1:], g.upshift_kmh[1:])),
            "gearbox.downshift_kmh: each down-shift speed must be below the up-shift speed of that gear")
    require(e.lambda_sensor_range[0] < 1.0 < e.lambda_sensor_range[1],
            "engine.lambda_sensor_range: need [rich limit < 1, lean limit > 1]")
    require(e.throttle_leak_area_m2 < e.throttle_discharge_coefficient * math.pi * e.throttle_diameter_m ** 2 / 4.0,
            "engine.throttle_leak_area_m2: must be below the open throttle's effective area")
    c0, c1, c2 = e.volumetric_efficiency
    require(all(c0 + c1 * n + c2 * n * n > 0.0 for n in (0.0, e.max_speed_rpm / 1000.0)),
            "engine.volumetric_efficiency: must be positive from standstill to max_speed_rpm")
    require(e.idle_speed_rpm < e.launch_speed_rpm < e.max_speed_rpm,
            "engine: need idle_speed_rpm < launch_speed_rpm < max_speed_rpm")
    require(e.idle_speed_rpm < e.charge_speed_rpm < e.max_speed_rpm,
            "engine: need idle_speed_rpm < charge_speed_rpm < max_speed_rpm")
    require(len(b.ocv_soc) == len(b.ocv_factor) >= 2, "battery.ocv_soc and battery.ocv_factor: need equal lengths, at least 2")
    require(all(a < c for a, c in zip(b.ocv_soc, b.ocv_soc[1:])), "battery.ocv_soc: must increase strictly")
    require(b.ocv_soc[0] <= 0.0 and b.ocv_soc[-1] >= 1.0, "battery.ocv_soc: must span SOC 0 to 1")
    require(s.soc_low < s.soc_high, f"supervisor.soc_low ({s.soc_low}) must be below supervisor.soc_high ({s.soc_high})")
    require(s.decouple_speed_rpm < s.couple_speed_rpm,
            "supervisor.decouple_speed_rpm must be below supervisor.couple_speed_rpm (hysteresis)")
    require(s.decouple_speed_rpm >= e.idle_speed_rpm,
            "supervisor.decouple_speed_rpm must not be below engine.idle_speed_rpm (the engine would stall)")
    require(s.traction_off_n < s.traction_on_n, "supervisor.traction_off_n must be below supervisor.traction_on_n")
    require(s.brake_on_n < s.brake_off_n <= s.traction_off_n,
            "supervisor: need brake_on_n < brake_off_n <= traction_off_n")
    require(s.ice_only_hysteresis_kmh < s.ice_only_speed_kmh, "supervisor.ice_only_hysteresis_kmh too large")


def _build(raw: dict, source: str) -> VehicleParameters:
    if not isinstance(raw, dict):
        raise ParameterError(f"{source}: the file must be a TOML table")
    params = _from_dict_root(raw, source)
    try:
        _check_consistency(params)
    except ParameterError as err:
        raise ParameterError(f"{source}: {err}") from None
    return params


def _from_dict_root(raw: dict, source: str) -> VehicleParameters:
    names = [f.name for f in dataclasses.fields(VehicleParameters) if f.name != "source"]
    unknown = sorted(set(raw) - set(names))
    if unknown:
        raise ParameterError(f"{source}: unknown section [{unknown[0]}]; known sections: {', '.join(names)}")
    values = {}
    for f in dataclasses.fields(VehicleParameters):
        if f.name == "source":
            continue
        if f.name not in raw:
            raise ParameterError(f"{source}: section [{f.name}] is missing")
        try:
            values[f.name] = _from_dict(_SECTIONS[f.type], raw[f.name], f.name)
        except ParameterError as err:
            raise ParameterError(f"{source}: {err}") from None
    return VehicleParameters(**values, source=source)


def load_vehicle(path: str | Path | None = None) -> VehicleParameters:
    """Read vehicle parameters from a TOML file, at every call; ``None`` gives the bundled default
    vehicle, parsed once per process (a VehicleParameters is immutable)."""
    if path is None:
        return _bundled_vehicle()
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"{p}: vehicle file not found; give the path to a TOML file")
    return _parsed(p.read_text(encoding="utf-8"), str(p))


@functools.cache
def _bundled_vehicle() -> VehicleParameters:
    """The bundled default vehicle, parsed at the first call."""
    text = resources.files("hybrid_hev.data").joinpath("default_vehicle.toml").read_text(encoding="utf-8")
    return _parsed(text, "bundled:default_vehicle.toml")


def _parsed(text: str, source: str) -> VehicleParameters:
    """The vehicle of TOML ``text``; ``source`` names the file in error messages."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"{source}: not valid TOML ({err})") from None
    return _build(raw, source)


def _flatten(obj, prefix: str, out: dict) -> None:
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            _flatten(value, name + "_", out)
        elif isinstance(value, tuple):
            out[name] = _floats(value)
        elif isinstance(value, (int, float, bool)):
            out[name] = float(value)


_RPM = math.pi / 30.0
_FULL_LOAD_POINTS = 64  # speeds of the derived full-load curve, from standstill to max_speed_rpm


def _floats(values) -> tuple[float, ...]:
    """A short table as a tuple of floats (the parameter record holds it as a sub-array; compiled
    functions called with a part of the tuple read it without counting references, as they would an
    array's)."""
    return tuple(float(v) for v in values)


def _model_values(params: VehicleParameters, strategy: str) -> dict[str, Any]:
    """The values the compiled model reads, by name: SI units (rad/s), clutch chosen by strategy."""
    flat: dict[str, Any] = {}
    _flatten(params, "", flat)
    flat.pop("source", None)
    clutch = params.clutch.conventional if strategy == "ice" else params.clutch.hybrid
    flat["clutch_max_torque_nm"] = clutch.max_torque_nm
    flat["clutch_inertia_kgm2"] = clutch.inertia_kgm2
    for key in [k for k in flat if k.endswith("_rpm")]:
        flat[key.removesuffix("_rpm") + "_rad_s"] = flat.pop(key) * _RPM
    flat["gearbox_ratios"] = _floats((0.0, *params.gearbox.ratios))
    gear_inertias = np.concatenate(([0.0], params.gearbox.gear_inertias_kgm2))
    flat["gearbox_gear_inertias_kgm2"] = _floats(gear_inertias)
    # derived: output-shaft body of eq. 2.2 per gear (J_t + J_gear + J_p), and the car at the wheels
    flat["gearbox_output_body_inertias_kgm2"] = _floats(params.gearbox.output_inertia_kgm2 + gear_inertias
                                                        + params.propeller_shaft.inertia_kgm2)
    v = params.vehicle
    flat["vehicle_equivalent_inertia_kgm2"] = v.wheel_inertia_kgm2 + v.mass_kg * v.wheel_radius_m ** 2
    flat["gearbox_upshift_mps"] = _floats(np.asarray(params.gearbox.upshift_kmh) / 3.6)
    flat["gearbox_downshift_mps"] = _floats(np.asarray(params.gearbox.downshift_kmh) / 3.6)
    flat["strategy_code"] = float({"hybrid": 0, "ice": 1, "electric": 2}[strategy])
    flat["emission_model"] = emission_model()
    # derived: the engine's full-load curve, the steady state of its model at full throttle
    speeds = np.linspace(0.0, flat["engine_max_speed_rad_s"], _FULL_LOAD_POINTS)
    flat["engine_full_load_speed_rad_s"] = speeds
    flat["engine_model"] = _engine_model(params.engine)
    torque = np.zeros_like(speeds)
    derived_full_load_curve(speeds, flat["engine_model"], torque)
    flat["engine_full_load_torque_nm"] = torque
    speeds.flags.writeable = torque.flags.writeable = False  # shared by every run of these parameters
    # derived, for the resets: the manifold pressure that cranking leaves at idle, and the catalyst's
    # HC efficiency in the excess air of an engine run-down (the lean end of its table)
    flat["engine_cranking_manifold_pressure_pa"] = closed_throttle_pressure(flat["engine_idle_speed_rad_s"],
                                                                            flat["engine_model"])
    flat["catalyst_run_down_hc_efficiency"] = catalyst_efficiencies(math.inf, flat["emission_model"])[2]
    return flat


def _engine_model(engine: Engine) -> EngineModel:
    """The [engine] section as a small tuple of floats (lists as tuples) with its derived flow-function
    constants, the argument of the compiled engine and ECU functions: passing it costs the hot path no
    reference counting of arrays, and the flow no powers of constants."""
    values = {k: _floats(v) if isinstance(v, (list, tuple)) else float(v)
              for k, v in dataclasses.asdict(engine).items()}
    return EngineModel(**values, **flow_function_constants(engine.heat_capacity_ratio))


# One class at module level (every vehicle file has the same fields): numba's on-disk cache keys the
# compiled flow on its argument types, and a new process finds this class again by its name.
ModelParameters = namedtuple("ModelParameters", sorted(_model_values(load_vehicle(), "hybrid")))


@functools.lru_cache(maxsize=32)
def model_parameters(params: VehicleParameters, strategy: str):
    """The flat namedtuple of the model's parameters: SI units (rad/s), clutch chosen by strategy.
    Compiled code reads it as :func:`hybrid_hev.parameter_record.parameter_record`. Derived once per
    vehicle and strategy (about 1 ms: the full-load curve is the engine model's steady state); its
    two arrays are read-only."""
    return ModelParameters(**_model_values(params, strategy))
