import math

import numpy as np
import pytest

from hybrid_hev.drive_cycle import CycleError, DriveCycle, bundled_cycles, load_cycle

BUNDLED = ["eudc", "ftp75", "hwfet", "nedc", "udds"]

# name, points, duration (s), distance (km), max speed (km/h), from cycles/README.md
README_TABLE = [
    ("udds", 1370, 1369, 11.9904, 91.2513),
    ("hwfet", 766, 765, 16.5068, 96.4013),
    ("ftp75", 1875, 1874, 17.7697, 91.2513),
    ("nedc", 1181, 1180, 11.0132, 120.0),
    ("eudc", 401, 400, 6.9549, 120.0),
]


def write(tmp_path, text, name="trace.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture
def ramp(tmp_path):
    """0 -> 10 m/s in 10 s, hold for 10 s, down to 4 m/s in 10 s."""
    return load_cycle(write(tmp_path, "time_s,speed_mps\n0,0\n10,10\n20,10\n30,4\n"))


def test_bundled_cycles_lists_the_five_traces():
    assert bundled_cycles() == BUNDLED


@pytest.mark.parametrize(("name", "points", "duration_s", "distance_km", "max_speed_kmh"), README_TABLE)
def test_bundled_cycle_matches_readme_table(name, points, duration_s, distance_km, max_speed_kmh):
    cycle = load_cycle(name)
    assert cycle.name == name
    assert cycle.source == f"bundled:{name}"
    assert cycle.time_s.size == points
    assert cycle.duration_s == duration_s
    assert abs(cycle.distance_km - distance_km) <= 1e-4
    assert abs(cycle.max_speed_kmh - max_speed_kmh) <= 1e-4
    assert cycle.speed_mps[0] == 0 and cycle.speed_mps[-1] == 0
    assert np.all(cycle.grade_rad == 0)


def test_bundled_header_holds_the_comment_lines_without_marker():
    header = load_cycle("udds").header
    assert header[0] == "name: UDDS"
    assert "duration_s: 1369" in header
    assert not any(line.startswith("#") for line in header)


def test_ftp75_phase_3_repeats_udds_phase_1():
    udds, ftp75 = load_cycle("udds"), load_cycle("ftp75")
    np.testing.assert_array_equal(ftp75.speed_mps[:1370], udds.speed_mps)
    np.testing.assert_array_equal(ftp75.speed_mps[1370:], udds.speed_mps[1:506])


def test_bare_name_is_case_insensitive():
    upper, lower = load_cycle("UDDS"), load_cycle("udds")
    assert upper.name == "udds"
    np.testing.assert_array_equal(upper.speed_mps, lower.speed_mps)


def test_a_bundled_cycle_is_parsed_once_and_cannot_be_changed():
    """Bundled cycles are package data: every load returns the one parsed, read-only cycle."""
    first, again = load_cycle("ftp75"), load_cycle("FTP75")
    assert again is first
    with pytest.raises(ValueError, match="read-only"):
        first.speed_mps[0] = 1.0


def test_unknown_name_suggests_closest_bundled_cycle():
    with pytest.raises(CycleError) as excinfo:
        load_cycle("ftp57")
    assert str(excinfo.value) == (
        "unknown cycle 'ftp57': did you mean 'ftp75'? "
        "bundled cycles: eudc, ftp75, hwfet, nedc, udds; or give a path to a CSV file"
    )


def test_unknown_name_without_close_match_lists_bundled_cycles():
    with pytest.raises(CycleError) as excinfo:
        load_cycle("wltc")
    message = str(excinfo.value)
    assert "did you mean" not in message
    assert "bundled cycles: eudc, ftp75, hwfet, nedc, udds" in message


def test_name_with_csv_suffix_is_a_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "time_s,speed_kmh\n0,0\n1,7.2\n", name="udds.csv")
    cycle = load_cycle("udds.csv")
    assert cycle.source == "udds.csv"
    assert cycle.time_s.size == 2


def test_path_as_str_and_pathlike_give_the_same_cycle(tmp_path):
    path = write(tmp_path, "time_s,speed_kmh\n0,0\n1,7.2\n", name="route.csv")
    from_path, from_str = load_cycle(path), load_cycle(str(path))
    assert from_path.name == from_str.name == "route"
    assert from_path.source == from_str.source == str(path)
    np.testing.assert_array_equal(from_path.speed_mps, [0.0, 2.0])


def test_arrays_are_read_only_contiguous_float64(ramp):
    for array in (ramp.time_s, ramp.speed_mps, ramp.grade_rad):
        assert array.dtype == np.float64
        assert array.flags.c_contiguous
        with pytest.raises(ValueError):
            array[0] = 1.0


def test_constructor_copies_and_leaves_the_callers_arrays_writable():
    time_s = np.array([0, 1, 2])
    cycle = DriveCycle("t", time_s, np.zeros(3), np.zeros(3), "test", ["a"])
    time_s[0] = 5
    assert cycle.time_s[0] == 0.0
    assert cycle.time_s.dtype == np.float64
    assert cycle.header == ("a",)


@pytest.mark.parametrize(
    ("time_s", "speed_mps"),
    [([0, 1], [0, 1, 2]), ([0], [0]), ([0, 2, 1], [0, 0, 0]), ([[0, 1]], [[0, 1]])],
    ids=["length-mismatch", "one-sample", "not-increasing", "2-d"],
)
def test_constructor_rejects_unusable_arrays(time_s, speed_mps):
    with pytest.raises(CycleError, match="test: "):
        DriveCycle("t", time_s, speed_mps, np.zeros_like(speed_mps, dtype=float), "test", ())


def test_summary_properties(ramp):
    assert ramp.duration_s == 30.0
    assert ramp.distance_m == pytest.approx(50 + 100 + 70)
    assert ramp.distance_km == pytest.approx(0.22)
    assert ramp.max_speed_kmh == pytest.approx(36.0)
    np.testing.assert_allclose(ramp.speed_kmh, [0.0, 36.0, 36.0, 14.4])


def test_speed_at_interpolates_linearly_and_clamps(ramp):
    assert ramp.speed_at(5) == pytest.approx(5.0)
    assert ramp.speed_at(25) == pytest.approx(7.0)
    np.testing.assert_allclose(ramp.speed_at([-5, 0, 2.5, 10, 15, 30, 99]), [0, 0, 2.5, 10, 10, 4, 4])


@pytest.mark.parametrize(
    ("t", "expected"),
    [(-1, 0.0), (0, 1.0), (5, 1.0), (9.999, 1.0), (10, 0.0), (19.999, 0.0), (20, -0.6), (30, -0.6), (31, 0.0)],
)
def test_acceleration_at_is_the_right_continuous_segment_slope(ramp, t, expected):
    assert ramp.acceleration_at(t) == pytest.approx(expected)


def test_acceleration_at_is_vectorised(ramp):
    result = ramp.acceleration_at(np.array([[0, 10], [20, 30]]))
    assert result.shape == (2, 2)
    np.testing.assert_allclose(result, [[1.0, 0.0], [-0.6, -0.6]])
    assert isinstance(ramp.acceleration_at(5), float)


@pytest.mark.parametrize(
    ("column", "value", "expected_mps"),
    [("speed_kmh", "36", 10.0), ("speed_mps", "10", 10.0), ("speed_mph", "10", 4.4704), ("speed_mph", "50", 22.352)],
)
def test_speed_units_are_converted_to_mps(tmp_path, column, value, expected_mps):
    cycle = load_cycle(write(tmp_path, f"time_s,{column}\n0,0\n60,{value}\n"))
    assert cycle.speed_mps[1] == pytest.approx(expected_mps, rel=1e-12)


def test_grade_fraction_becomes_slope_angle_and_columns_may_be_reordered(tmp_path):
    cycle = load_cycle(write(tmp_path, "grade,speed_kmh,time_s\n0.02,0,0\n-0.1,3.6,1\n0.5,3.6,2\n"))
    np.testing.assert_array_equal(cycle.time_s, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(cycle.speed_mps, [0.0, 1.0, 1.0])
    np.testing.assert_allclose(cycle.grade_rad, [0.019997333973150535, -0.09966865249116204, 0.4636476090008061])
    assert math.tan(cycle.grade_rad[0]) == pytest.approx(0.02)


def test_comments_blank_lines_and_whitespace(tmp_path):
    text = "# name: route\n#no space\n\n time_s , speed_kmh \n0,0\n# mid-data note\n\n1 , 3.6\n#\n2,7.2\n"
    cycle = load_cycle(write(tmp_path, text))
    assert cycle.header == ("name: route", "no space")
    np.testing.assert_allclose(cycle.speed_mps, [0.0, 1.0, 2.0])


def test_windows_line_endings_and_byte_order_mark(tmp_path):
    path = tmp_path / "trace.csv"
    path.write_bytes(b"\xef\xbb\xbf# excel\r\ntime_s,speed_kmh\r\n0,0\r\n1,3.6\r\n")
    cycle = load_cycle(path)
    assert cycle.header == ("excel",)
    np.testing.assert_allclose(cycle.speed_mps, [0.0, 1.0])


def test_cycle_error_is_a_value_error():
    assert issubclass(CycleError, ValueError)


def test_missing_file(tmp_path):
    path = tmp_path / "absent.csv"
    with pytest.raises(CycleError) as excinfo:
        load_cycle(path)
    message = str(excinfo.value)
    assert message.startswith(f"{path}: file not found")
    assert "eudc, ftp75, hwfet, nedc, udds" in message


# name, file text, line number named in the message (None: no line), key phrase
ERROR_CASES = [
    ("empty-file", "", None, "no header line"),
    ("only-comments", "# name: x\n\n# more\n", None, "no header line"),
    ("data-instead-of-header", "# c\n0,0\n1,1\n", 2, "where the header was expected"),
    ("semicolon-delimiter", "time_s;speed_kmh\n0;0\n", 1, "the delimiter must be a comma"),
    ("tab-delimiter", "# c\ntime_s\tspeed_kmh\n0\t0\n", 2, "the delimiter must be a comma"),
    ("missing-time", "speed_kmh\n0\n1\n", 1, "no 'time_s' column"),
    ("missing-speed", "time_s,grade\n0,0\n1,0\n", 1, "no speed column; give exactly one of speed_kmh"),
    ("two-speed-columns", "time_s,speed_kmh,speed_mph\n0,0,0\n", 1, "2 speed columns (speed_kmh, speed_mph)"),
    ("duplicated-column", "time_s,speed_kmh,time_s\n0,0,0\n", 1, "duplicated column 'time_s'"),
    ("unknown-column", "time_s,speed_kmh,temp_c\n0,0,20\n", 1, "unknown column 'temp_c'; accepted columns are"),
    ("too-many-cells", "time_s,speed_kmh\n0,0\n1,1,1\n", 3, "expected 2 cells (time_s, speed_kmh), found 3"),
    ("too-few-cells", "time_s,speed_kmh\n0,0\n\n1\n", 4, "expected 2 cells (time_s, speed_kmh), found 1"),
    ("non-numeric", "time_s,speed_kmh\n0,0\n1,fast\n", 3, "speed_kmh value 'fast' is not a number"),
    ("empty-cell", "time_s,speed_kmh\n0,0\n,1\n", 3, "time_s value '' is not a number"),
    ("decimal-comma", "time_s,speed_kmh\n0,0\n1,\"1,5\"\n", 3, "expected 2 cells (time_s, speed_kmh), found 3"),
    ("nan", "time_s,speed_kmh\n0,0\n1,nan\n", 3, "speed_kmh value 'nan' is not finite"),
    ("infinite", "time_s,speed_kmh\n0,0\ninf,1\n", 3, "time_s value 'inf' is not finite"),
    ("duplicate-time", "time_s,speed_kmh\n0,0\n1,1\n1,2\n", 4, "time 1.0 s is not after the previous 1.0 s"),
    ("decreasing-time", "time_s,speed_kmh\n0,0\n# c\n2,1\n1,2\n", 5, "time 1.0 s is not after the previous 2.0 s"),
    ("negative-speed", "time_s,speed_kmh\n0,0\n1,-1.5\n", 3, "speed_kmh value -1.5 is negative"),
    ("one-data-row", "time_s,speed_kmh\n0,0\n", None, "found 1 data rows after the header on line 1"),
    ("no-data-rows", "# c\ntime_s,speed_kmh\n# c\n", None, "found 0 data rows after the header on line 2"),
    ("negative-first-time", "time_s,speed_kmh\n-1,0\n0,0\n", 2, "first time -1.0 s is negative"),
    ("acceleration", "time_s,speed_kmh\n0,0\n1,0\n2,40\n", 4,
     "acceleration 11.1 m/s^2 between t = 1.0 s and t = 2.0 s exceeds 10"),
    ("deceleration", "time_s,speed_mps\n0,20\n1,20\n1.5,12\n", 4,
     "acceleration -16 m/s^2 between t = 1.0 s and t = 1.5 s exceeds 10"),
    ("speed-too-high", "time_s,speed_kmh\n0,0\n100,300.5\n", 3, "(300.5 km/h) is above 300 km/h"),
    ("mph-too-high", "time_s,speed_mph\n0,0\n100,190\n", 3, "speed_mph value 190.0 (305.8 km/h) is above 300 km/h"),
    ("grade-too-steep", "time_s,speed_kmh,grade\n0,0,0\n1,0,2\n", 3, "grade 2.0 exceeds 0.5 in magnitude"),
    ("grade-too-steep-downhill", "time_s,speed_kmh,grade\n0,0,-0.51\n1,0,0\n", 2, "grade -0.51 exceeds 0.5"),
]


@pytest.mark.parametrize(("text", "line", "phrase"), [case[1:] for case in ERROR_CASES],
                         ids=[case[0] for case in ERROR_CASES])
def test_malformed_file_raises_cycle_error(tmp_path, text, line, phrase):
    path = write(tmp_path, text)
    with pytest.raises(CycleError) as excinfo:
        load_cycle(path)
    message = str(excinfo.value)
    assert message.startswith(str(path))
    assert phrase in message
    assert "\n" not in message
    if line is None:
        assert " line " not in message.split(":")[0]
    else:
        assert message.startswith(f"{path} line {line}: ")


def test_limits_are_inclusive(tmp_path):
    """Exactly 10 m/s^2, 300 km/h and grade 0.5 are accepted."""
    accelerating = load_cycle(write(tmp_path, "time_s,speed_mps,grade\n0,0,0.5\n1,10,-0.5\n", name="a.csv"))
    assert accelerating.acceleration_at(0) == pytest.approx(10.0)
    np.testing.assert_allclose(accelerating.grade_rad, [math.atan(0.5), -math.atan(0.5)])
    fast = load_cycle(write(tmp_path, "time_s,speed_kmh\n0,0\n100,300\n", name="b.csv"))
    assert fast.max_speed_kmh == pytest.approx(300.0)


@pytest.mark.parametrize("name, cold", [("ftp75", True), ("udds", True), ("nedc", True), ("eudc", False),
                                        ("hwfet", False)])
def test_bundled_cycles_say_whether_they_start_cold(name, cold):
    assert load_cycle(name).cold_start is cold


def test_a_cycle_without_a_start_comment_starts_cold(ramp):
    assert ramp.cold_start


@pytest.mark.parametrize("lines", [("start: warm",), ("start: hot", "start: cold"), ("start:",)])
def test_start_comment_must_say_cold_or_hot_once(lines):
    with pytest.raises(CycleError, match="start"):
        DriveCycle("c", [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], "test", lines)


def _searched(xs, ys, x):
    """Linear interpolation with the bracket found by a binary search (the look-up's reference)."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    k = np.searchsorted(xs, x, side="right") - 1
    return ys[k] + (x - xs[k]) / (xs[k + 1] - xs[k]) * (ys[k + 1] - ys[k])


@pytest.mark.parametrize("xs", [np.arange(0.0, 1875.0),                          # a 1 Hz drive cycle
                                np.linspace(0.0, 733.0, 64),                    # the full-load curve
                                np.cumsum(np.random.default_rng(3).uniform(0.1, 3.0, 200)),  # uneven
                                np.array([0.0, 1.0, 1.0, 2.0, 4.0])])           # a step
def test_the_compiled_look_up_brackets_every_point_as_a_binary_search_does(xs):
    from hybrid_hev.physics.tables import interp_linear
    ys = np.cos(xs) + xs
    inside = np.random.default_rng(4).uniform(xs[0] - 1.0, xs[-1] + 1.0, 2000)
    points = np.concatenate([inside, xs, np.nextafter(xs, -np.inf), np.nextafter(xs, np.inf)])
    for x in points:
        assert interp_linear(xs, ys, x) == _searched(xs, ys, x), x
