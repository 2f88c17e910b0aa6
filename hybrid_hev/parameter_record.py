"""The model's parameters as a numpy record, the form compiled code receives them in.

numba passes a named tuple by value: every call of a compiled function from another copies each of
its numbers, and a call from Python converts each. The powertrain's parameters are about 450 numbers,
and the flow is called about 400,000 times in a run of FTP-75: with the tuple an evaluation of the
flow took 252 ns over FTP-75 hybrid's states, with the record 168 ns, and each call from Python spent
about 7 µs converting the tuple. An array is passed as
its few descriptor words, whatever its element holds, and the flow reads from the record only the
numbers it uses. The record travels in an array of one element because numba converts an array from
Python in well under a microsecond, a bare record (``numpy.void``) in about 20 µs: it builds the
record's buffer format, some 450 fields long, at each call. Python code (guards' thresholds, resets,
reports) keeps reading the named tuple; the trace, which hands the record to the compiled flow, reads
its two constants from it too.

The record holds the same numbers as the tuple, field by field (nested tuples as nested records,
tuples of numbers as sub-arrays), so the compiled code reads it with the same expressions and computes
the same results, bit for bit. Its numba type depends on the tuple's structure only: every vehicle
file with the same number of table points shares the compiled code.
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["parameter_record"]


def parameter_record(p) -> np.ndarray:
    """The named tuple ``p`` (of floats, tuples of floats, 1-D float arrays and such named tuples) as
    a numpy record with the same fields, in an array of one element."""
    return np.array([p], dtype=_record_dtype(_structure(p, "p")))


def _structure(value, name: str):
    """The record's layout for ``value``: (field, layout) pairs for a named tuple, the length of a
    sequence of numbers, None for a number."""
    if hasattr(value, "_fields"):
        return tuple((field, _structure(getattr(value, field), f"{name}.{field}")) for field in value._fields)
    if isinstance(value, (tuple, np.ndarray)):
        items = np.asarray(value)
        if items.ndim != 1 or items.dtype.kind not in "fi":
            raise TypeError(f"parameter {name}: expected a flat sequence of numbers, got {value!r}")
        return len(items)
    if isinstance(value, (float, int)) and not isinstance(value, bool):
        return None
    raise TypeError(f"parameter {name}: expected a number, got {type(value).__name__}")


@functools.cache
def _record_dtype(structure) -> np.dtype:
    if structure is None:
        return np.dtype(np.float64)
    if isinstance(structure, int):
        return np.dtype((np.float64, (structure,)))
    return np.dtype([(field, _record_dtype(inner)) for field, inner in structure])
