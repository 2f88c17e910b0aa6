"""Vehicle parameters: the bundled file holds the thesis values, and malformed files fail with a
ParameterError that names the file and the offending key (or the problem).

Error cases start from the text of the bundled default_vehicle.toml and change exactly one thing, so
each case checks one rule of the loader.
"""

import math
import re
import tomllib
from importlib import resources

import numpy as np
import pytest

import hybrid_hev as hh
from hybrid_hev.parameters import ParameterError, VehicleParameters, load_vehicle, model_parameters

BUNDLED_TEXT = resources.files("hybrid_hev.data").joinpath("default_vehicle.toml").read_text(encoding="utf-8")


# --- editing the bundled text, line by line, inside one [section] ------------------------------------

def _section_span(lines, section):
    """(first line after the header, end) of ``[section]`` in ``lines``."""
    header = f"[{section}]"
    start = next(i for i, line in enumerate(lines) if line.strip() == header) + 1
    end = next((i for i in range(start, len(lines)) if lines[i].lstrip().startswith("[")), len(lines))
    return start, end


def _key_line(lines, section, key):
    start, end = _section_span(lines, section)
    pattern = re.compile(rf"^\s*{re.escape(key)}\s*=")
    return next(i for i in range(start, end) if pattern.match(lines[i]))


def set_value(text, section, key, value):
    """``text`` with ``key`` of ``[section]`` set to the TOML literal ``value``."""
    lines = text.split("\n")
    lines[_key_line(lines, section, key)] = f"{key} = {value}"
    return "\n".join(lines)


def remove_key(text, section, key):
    lines = text.split("\n")
    del lines[_key_line(lines, section, key)]
    return "\n".join(lines)


def add_key(text, section, line):
    lines = text.split("\n")
    start, _ = _section_span(lines, section)
    lines.insert(start, line)
    return "\n".join(lines)


def remove_section(text, section):
    lines = text.split("\n")
    start, end = _section_span(lines, section)
    del lines[start - 1:end]
    return "\n".join(lines)


def write(tmp_path, text, name="vehicle.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# --- the bundled vehicle -----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle()


@pytest.fixture(scope="module")
def raw():
    return tomllib.loads(BUNDLED_TEXT)


def test_bundled_vehicle_loads(vehicle):
    assert isinstance(vehicle, VehicleParameters)
    assert vehicle.source == "bundled:default_vehicle.toml"
    assert hh.load_vehicle() == vehicle


def test_bundled_vehicle_is_parsed_once_and_a_file_at_every_call(tmp_path):
    """The bundled vehicle is one frozen object per process (as the bundled cycles are); a vehicle file
    is read again at each call, so an edit between two runs reaches the second."""
    assert load_vehicle() is load_vehicle()
    with pytest.raises(AttributeError):
        load_vehicle().vehicle.mass_kg = 1.0
    path = write(tmp_path, BUNDLED_TEXT)
    first = load_vehicle(path)
    path.write_text(set_value(BUNDLED_TEXT, "vehicle", "mass_kg", "1600.0"), encoding="utf-8")
    assert load_vehicle(path).vehicle.mass_kg == 1600.0
    assert first.vehicle.mass_kg == load_vehicle().vehicle.mass_kg


def test_unmodified_copy_of_the_bundled_file_loads_to_the_same_values(tmp_path, vehicle):
    """Baseline of the error cases below: the copied text is valid, only the edit breaks it."""
    path = write(tmp_path, BUNDLED_TEXT)
    copy = load_vehicle(path)
    assert copy.source == str(path)
    assert copy.replace() == copy
    for section in ("vehicle", "clutch", "gearbox", "propeller_shaft", "final_drive", "drive_shaft", "engine",
                    "machine", "battery", "driver", "supervisor"):
        assert getattr(copy, section) == getattr(vehicle, section)
    # the edit helpers round-trip: setting a key to its own value changes nothing
    same = set_value(BUNDLED_TEXT, "vehicle", "mass_kg", "1500.0")
    assert load_vehicle(write(tmp_path, same, "same.toml")).vehicle == vehicle.vehicle


def test_table_2_1_clutches(vehicle, raw):
    assert vehicle.clutch.hybrid.max_torque_nm == 200.0
    assert vehicle.clutch.hybrid.inertia_kgm2 == 0.05
    assert vehicle.clutch.conventional.max_torque_nm == 500.0
    assert vehicle.clutch.conventional.inertia_kgm2 == 0.1
    assert raw["clutch"]["hybrid"] == {"max_torque_nm": 200.0, "inertia_kgm2": 0.05}
    assert raw["clutch"]["conventional"] == {"max_torque_nm": 500.0, "inertia_kgm2": 0.1}


def test_table_2_2_shafts(vehicle, raw):
    assert (vehicle.propeller_shaft.stiffness_nm_per_rad, vehicle.propeller_shaft.damping_nms_per_rad) == (5000.0, 15.0)
    assert (vehicle.drive_shaft.stiffness_nm_per_rad, vehicle.drive_shaft.damping_nms_per_rad) == (1000.0, 1.0)
    assert raw["propeller_shaft"]["stiffness_nm_per_rad"] == 5000.0
    assert raw["propeller_shaft"]["damping_nms_per_rad"] == 15.0
    assert raw["drive_shaft"] == {"stiffness_nm_per_rad": 1000.0, "damping_nms_per_rad": 1.0}


def test_table_2_5_shift_speeds(vehicle, raw):
    assert vehicle.gearbox.upshift_kmh == (0.0, 10.0, 40.0, 70.0, 100.0)
    assert vehicle.gearbox.downshift_kmh == (0.0, 2.0, 25.0, 50.0, 80.0)
    assert list(vehicle.gearbox.upshift_kmh) == raw["gearbox"]["upshift_kmh"]
    assert list(vehicle.gearbox.downshift_kmh) == raw["gearbox"]["downshift_kmh"]


def test_supervisor_thresholds_of_section_2_6_1_1(vehicle, raw):
    s = vehicle.supervisor
    assert (s.soc_low, s.soc_high) == (0.3, 0.5)
    assert s.ice_only_speed_kmh == 130.0
    assert s.charging_torque_nm == 20.0
    for key in ("soc_low", "soc_high", "ice_only_speed_kmh", "charging_torque_nm"):
        assert getattr(s, key) == raw["supervisor"][key]


def test_every_key_of_the_file_reaches_the_parameters(vehicle, raw):
    """Nothing in the file is dropped or altered on the way in (lists become tuples)."""
    def walk(node, obj, where):
        for key, value in node.items():
            attr = getattr(obj, key)
            if isinstance(value, dict):
                walk(value, attr, f"{where}.{key}")
            elif isinstance(value, list):
                assert attr == tuple(float(v) for v in value), f"{where}.{key}"
            else:
                assert attr == float(value), f"{where}.{key}"
    walk(raw, vehicle, "")


@pytest.mark.parametrize("strategy, expected", [("ice", "conventional"), ("hybrid", "hybrid"),
                                                ("electric", "hybrid")])
def test_model_parameters_picks_the_clutch_of_the_strategy(vehicle, strategy, expected):
    p = model_parameters(vehicle, strategy)
    spec = getattr(vehicle.clutch, expected)
    assert p.clutch_max_torque_nm == spec.max_torque_nm
    assert p.clutch_inertia_kgm2 == spec.inertia_kgm2


def test_model_parameters_follow_a_replaced_clutch(vehicle):
    v = vehicle.replace(**{"clutch.conventional.max_torque_nm": 321.0, "clutch.hybrid.inertia_kgm2": 0.07})
    assert model_parameters(v, "ice").clutch_max_torque_nm == 321.0
    assert model_parameters(v, "ice").clutch_inertia_kgm2 == 0.1
    assert model_parameters(v, "hybrid").clutch_max_torque_nm == 200.0
    assert model_parameters(v, "hybrid").clutch_inertia_kgm2 == 0.07


def test_model_parameters_units(vehicle):
    p = model_parameters(vehicle, "hybrid")
    assert math.isclose(p.engine_idle_speed_rad_s, 800.0 * math.pi / 30.0)
    assert math.isclose(p.supervisor_couple_speed_rad_s, 1000.0 * math.pi / 30.0)
    np.testing.assert_array_equal(p.gearbox_ratios, [0.0, 3.54, 2.05, 1.38, 1.03, 0.82])
    np.testing.assert_allclose(p.gearbox_upshift_mps, np.array([0.0, 10.0, 40.0, 70.0, 100.0]) / 3.6)


# --- malformed files -------------------------------------------------------------------------------

ERROR_CASES = [
    # id, edit of the bundled text, words the message must contain (besides the file name)
    ("unknown key", lambda t: add_key(t, "vehicle", "colour_rgb = 1.0"), ["[vehicle]", "colour_rgb"]),
    ("unknown key in nested section", lambda t: add_key(t, "clutch.hybrid", "wear_mm = 1.0"),
     ["clutch.hybrid", "wear_mm"]),
    ("unknown section", lambda t: t + "\n[trailer]\nmass_kg = 300.0\n", ["trailer"]),
    ("missing key", lambda t: remove_key(t, "vehicle", "mass_kg"), ["vehicle.mass_kg", "missing"]),
    ("missing nested key", lambda t: remove_key(t, "clutch.conventional", "max_torque_nm"),
     ["clutch.conventional.max_torque_nm", "missing"]),
    ("missing section", lambda t: remove_section(t, "drive_shaft"), ["drive_shaft", "missing"]),
    ("string for a number", lambda t: set_value(t, "vehicle", "mass_kg", '"heavy"'),
     ["vehicle.mass_kg", "number", "heavy"]),
    ("boolean for a number", lambda t: set_value(t, "engine", "inertia_kgm2", "true"),
     ["engine.inertia_kgm2", "number"]),
    ("number for a list", lambda t: set_value(t, "gearbox", "ratios", "3.54"), ["gearbox.ratios", "list"]),
    ("string in a list", lambda t: set_value(t, "gearbox", "ratios", '[3.54, 2.05, "x", 1.03, 0.82]'),
     ["gearbox.ratios", "number"]),
    ("table for a number", lambda t: set_value(t, "vehicle", "mass_kg", "{ value = 1500.0 }"),
     ["vehicle.mass_kg"]),
    ("negative mass", lambda t: set_value(t, "vehicle", "mass_kg", "-1500.0"), ["vehicle.mass_kg", "-1500"]),
    ("zero mass", lambda t: set_value(t, "vehicle", "mass_kg", "0.0"), ["vehicle.mass_kg"]),
    ("zero inertia", lambda t: set_value(t, "engine", "inertia_kgm2", "0.0"), ["engine.inertia_kgm2"]),
    ("zero clutch inertia", lambda t: set_value(t, "clutch.hybrid", "inertia_kgm2", "0.0"),
     ["clutch.hybrid.inertia_kgm2"]),
    ("not finite", lambda t: set_value(t, "vehicle", "mass_kg", "nan"), ["vehicle.mass_kg", "finite"]),
    ("SOC above 1", lambda t: set_value(t, "battery", "initial_soc", "1.5"), ["battery.initial_soc"]),
    ("soc_low above soc_high", lambda t: set_value(t, "supervisor", "soc_low", "0.6"),
     ["supervisor.soc_low", "soc_high"]),
    ("soc_low equal to soc_high", lambda t: set_value(t, "supervisor", "soc_low", "0.5"),
     ["supervisor.soc_low", "soc_high"]),
    ("non-monotonic gear ratios", lambda t: set_value(t, "gearbox", "ratios", "[3.54, 2.05, 2.50, 1.03, 0.82]"),
     ["gearbox.ratios"]),
    ("list too short", lambda t: set_value(t, "gearbox", "ratios", "[3.54, 2.05, 1.38, 1.03]"),
     ["gearbox.ratios", "5"]),
    ("list too long", lambda t: set_value(t, "gearbox", "upshift_kmh", "[0.0, 10.0, 40.0, 70.0, 100.0, 130.0]"),
     ["gearbox.upshift_kmh", "5"]),
    ("volumetric efficiency with two coefficients",
     lambda t: set_value(t, "engine", "volumetric_efficiency", "[0.77, 0.09]"),
     ["engine.volumetric_efficiency", "3"]),
    ("lambda sensor range not around 1",
     lambda t: set_value(t, "engine", "lambda_sensor_range", "[1.1, 1.5]"),
     ["engine.lambda_sensor_range"]),
    ("volumetric efficiency negative at the rev limit",
     lambda t: set_value(t, "engine", "volumetric_efficiency", "[0.77, 0.09, -0.05]"),
     ["engine.volumetric_efficiency", "positive"]),
    ("throttle leak as large as the open throttle",
     lambda t: set_value(t, "engine", "throttle_leak_area_m2", "0.01"),
     ["engine.throttle_leak_area_m2"]),
    ("invalid TOML syntax", lambda t: set_value(t, "vehicle", "mass_kg", "= 1500.0"), ["TOML"]),
    ("section is a value", lambda t: "drive_shaft = 3.0\n" + remove_section(t, "drive_shaft"),
     ["[drive_shaft]", "table"]),
]


@pytest.mark.parametrize("edit, words", [c[1:] for c in ERROR_CASES], ids=[c[0] for c in ERROR_CASES])
def test_malformed_file_raises_parameter_error_naming_file_and_key(tmp_path, edit, words):
    text = edit(BUNDLED_TEXT)
    assert text != BUNDLED_TEXT
    path = write(tmp_path, text)
    with pytest.raises(ParameterError) as info:
        load_vehicle(path)
    message = str(info.value)
    assert str(path) in message
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"


def test_missing_file_raises_parameter_error_naming_it(tmp_path):
    path = tmp_path / "no_such_vehicle.toml"
    with pytest.raises(ParameterError, match="not found") as info:
        load_vehicle(path)
    assert str(path) in str(info.value)


def test_directory_instead_of_file_raises_parameter_error(tmp_path):
    with pytest.raises(ParameterError) as info:
        load_vehicle(tmp_path)
    assert str(tmp_path) in str(info.value)


def test_parameter_error_is_a_value_error():
    assert issubclass(ParameterError, ValueError)
    assert hh.ParameterError is ParameterError


def test_simulate_with_a_broken_vehicle_path_raises_parameter_error(tmp_path):
    path = write(tmp_path, set_value(BUNDLED_TEXT, "vehicle", "mass_kg", "-1.0"))
    with pytest.raises(ParameterError, match="vehicle.mass_kg"):
        hh.simulate("eudc", vehicle=path)


# --- replace -------------------------------------------------------------------------------------

def test_replace_changes_only_the_named_field(vehicle):
    v = vehicle.replace(**{"vehicle.mass_kg": 1600.0, "supervisor.active_damping_nms_per_rad": 0.0})
    assert v.vehicle.mass_kg == 1600.0
    assert v.supervisor.active_damping_nms_per_rad == 0.0
    assert vehicle.vehicle.mass_kg == 1500.0  # the original is untouched (frozen)
    assert v.vehicle.wheel_radius_m == vehicle.vehicle.wheel_radius_m
    assert v.engine == vehicle.engine and v.clutch == vehicle.clutch
    assert v.engine is vehicle.engine  # sections not named are shared, not copied
    assert v.source == vehicle.source


@pytest.mark.parametrize("path", ["vehicle.colour_rgb", "trailer.mass_kg", "clutch.hybrid.wear_mm",
                                  "clutch.racing.max_torque_nm", "mass_kg", "vehicle.mass_kg.value"])
def test_replace_unknown_dotted_path_raises(vehicle, path):
    with pytest.raises(ParameterError) as info:
        vehicle.replace(**{path: 1.0})
    assert path in str(info.value)


@pytest.mark.parametrize("path, value, key", [
    ("vehicle.mass_kg", -1.0, "vehicle.mass_kg"),
    ("engine.inertia_kgm2", 0.0, "engine.inertia_kgm2"),
    ("supervisor.soc_low", 0.7, "supervisor.soc_low"),
    ("gearbox.ratios", (3.54, 2.05), "gearbox.ratios"),
])
def test_replace_validates_like_the_loader(vehicle, path, value, key):
    with pytest.raises(ParameterError, match=re.escape(key)):
        vehicle.replace(**{path: value})
