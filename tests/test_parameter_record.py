"""The parameter record: the model's named tuple of parameters as compiled code receives it."""

import dataclasses
from collections import namedtuple

import numba as nb
import numpy as np
import pytest

from hybrid_hev.drive_cycle import load_cycle
from hybrid_hev.parameter_record import parameter_record
from hybrid_hev.parameters import load_vehicle, model_parameters
from hybrid_hev.simulate import Simulation


def leaves(value, path=()):
    """(path, value) of every number or sequence of numbers in a nested named tuple."""
    for field in value._fields:
        item = getattr(value, field)
        if hasattr(item, "_fields"):
            yield from leaves(item, path + (field,))
        else:
            yield path + (field,), item


@pytest.mark.parametrize("strategy", ["hybrid", "ice"])
def test_the_record_holds_every_number_of_the_tuple(strategy):
    p = model_parameters(load_vehicle(), strategy)
    params = parameter_record(p)
    assert params.shape == (1,)
    n = 0
    for path, value in leaves(p):
        field = params[0]
        for name in path:
            field = field[name]
        assert np.array_equal(np.asarray(field), np.asarray(value, dtype=float)), path
        n += np.size(value)
    assert n == params.dtype.itemsize // 8  # nothing else in it: every field is a float64


@nb.njit
def _read(params):
    p = params[0]
    return p.engine_model.displacement_m3 + p.gearbox_ratios[2] * p.final_drive_ratio, len(p.gearbox_ratios)


@nb.njit
def _read_tuple(p):
    return p.engine_model.displacement_m3 + p.gearbox_ratios[2] * p.final_drive_ratio, len(p.gearbox_ratios)


def test_compiled_code_reads_the_record_as_it_reads_the_tuple():
    p = model_parameters(load_vehicle(), "hybrid")
    assert _read(parameter_record(p)) == _read_tuple(p)


def test_vehicles_with_tables_of_the_same_lengths_share_one_compiled_type():
    a = parameter_record(model_parameters(load_vehicle(), "hybrid"))
    b = parameter_record(model_parameters(load_vehicle().replace(**{"clutch.hybrid.max_torque_nm": 150.0}), "ice"))
    assert a.dtype == b.dtype and nb.typeof(a) == nb.typeof(b)
    assert a[0]["clutch_max_torque_nm"] != b[0]["clutch_max_torque_nm"]


Table = namedtuple("Table", ["points", "scale"])
Outer = namedtuple("Outer", ["table", "gain"])


def test_a_table_of_another_length_is_another_type():
    three = parameter_record(Outer(Table((1.0, 2.0, 3.0), 2.0), 1.0))
    four = parameter_record(Outer(Table((1.0, 2.0, 3.0, 4.0), 2.0), 1.0))
    assert three.dtype != four.dtype
    assert list(four[0]["table"]["points"]) == [1.0, 2.0, 3.0, 4.0]


@pytest.mark.parametrize("bad, message", [
    ("fast", "parameter p.table.scale: expected a number, got str"),
    (True, "parameter p.table.scale: expected a number, got bool"),
    (np.zeros((2, 2)), "parameter p.table.scale: expected a flat sequence of numbers"),
    (("a", "b"), "parameter p.table.scale: expected a flat sequence of numbers"),
])
def test_what_is_not_a_number_is_refused_by_its_name(bad, message):
    with pytest.raises(TypeError, match=message.replace(".", r"\.")):
        parameter_record(Outer(Table((1.0, 2.0), bad), 1.0))


def test_runs_of_the_same_vehicle_share_their_parameters_and_others_get_their_own():
    eudc, vehicle = load_cycle("eudc"), load_vehicle()
    header = tuple(h for h in eudc.header if not h.lower().startswith("start:"))
    cold, hot = (dataclasses.replace(eudc, header=header + (f"start: {start}",)) for start in ("cold", "hot"))
    # an equal vehicle, another object (load_vehicle() gives the bundled one itself at every call)
    first, again = Simulation(cold, vehicle, "ice"), Simulation(cold, dataclasses.replace(vehicle), "ice")
    assert again.p_record is first.p_record and again.p is first.p  # equal vehicles: built once
    light_off = first.p_record[0]["catalyst_light_off_time_s"]
    assert light_off == first.p.catalyst_light_off_time_s == eudc.time_s[0] + vehicle.catalyst.light_off_time_s
    assert Simulation(hot, vehicle, "ice").p_record[0]["catalyst_light_off_time_s"] == -np.inf
    other = Simulation(cold, vehicle.replace(**{"supervisor.ecms_lambda": 3.1}), "hybrid")
    assert other.p_record[0]["supervisor_ecms_lambda"] == other.p.supervisor_ecms_lambda == 3.1
    assert first.p_record[0]["supervisor_ecms_lambda"] != 3.1
    assert other.p_record[0]["clutch_max_torque_nm"] != first.p_record[0]["clutch_max_torque_nm"]
