"""Sweep grids: the parameter points a study runs, from ``path=values`` axes and from point files.

An axis is ``path=v1,v2,...`` or ``path=lo:hi:step`` (``hi`` included), where ``path`` is a vehicle
parameter's dotted name as in the TOML file (``clutch.hybrid.max_torque_nm``). Axes combine as a
Cartesian product. A point file lists explicit points instead: a CSV file whose header names the
parameters and whose rows give their values, or a TOML file of ``[[point]]`` tables.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..parameters import check_parameter_path

__all__ = ["Axis", "parse_axis", "read_points", "cartesian_points"]

Point = tuple[tuple[str, float], ...]   # (parameter path, value) pairs, in axis order


@dataclass(frozen=True)
class Axis:
    """One swept parameter and its values."""

    path: str
    values: tuple[float, ...]


def parse_axis(text: str) -> Axis:
    """``"supervisor.soc_low=0.25:0.35:0.05"`` or ``"clutch.hybrid.max_torque_nm=120,160,200"``."""
    path, sep, spec = text.partition("=")
    path, spec = path.strip(), spec.strip()
    if not sep or not path or not spec:
        raise ValueError(f"'{text}': give a sweep axis as PATH=v1,v2,... or PATH=lo:hi:step")
    check_parameter_path(path)
    if ":" in spec:
        values = _range(text, spec)
    else:
        values = tuple(_number(text, cell) for cell in spec.split(","))
    if len(set(values)) != len(values):
        raise ValueError(f"'{text}': a value is repeated")
    return Axis(path, values)


def _number(where: str, cell: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise ValueError(f"'{where}': '{cell.strip()}' is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"'{where}': '{cell.strip()}' is not a finite number")
    return value


def _range(where: str, spec: str) -> tuple[float, ...]:
    parts = spec.split(":")
    if len(parts) != 3:
        raise ValueError(f"'{where}': a range is lo:hi:step")
    lo, hi, step = (_number(where, p) for p in parts)
    if not step > 0 or hi < lo:
        raise ValueError(f"'{where}': a range needs lo <= hi and step > 0")
    n = math.floor((hi - lo) / step + 1e-9)
    # rounded to 12 significant digits, so that 0.25 + 2 * 0.05 is 0.35 and not 0.35000000000000003
    return tuple(float(f"{lo + i * step:.12g}") for i in range(n + 1))


def cartesian_points(axes: list[Axis]) -> list[Point]:
    """Every combination of the axes' values, the last axis varying fastest."""
    return [tuple(zip((a.path for a in axes), combo)) for combo in itertools.product(*(a.values for a in axes))]


def read_points(path: str | Path) -> list[Point]:
    """The explicit points of a CSV or TOML point file."""
    p = Path(path)
    if not p.is_file():
        raise OSError(f"{p}: point file not found")
    text = p.read_text(encoding="utf-8-sig")
    if p.suffix == ".toml":
        points = _toml_points(p, text)
    elif p.suffix == ".csv":
        points = _csv_points(p, text)
    else:
        raise ValueError(f"{p}: a point file is .csv or .toml")
    if not points:
        raise ValueError(f"{p}: no points")
    return points


def _csv_points(p: Path, text: str) -> list[Point]:
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        return []
    header = [h.strip() for h in rows[0]]
    for name in header:
        check_parameter_path(name)
    points = []
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ValueError(f"{p}: row {number} has {len(row)} values for {len(header)} columns")
        points.append(tuple((name, _number(f"{p}: row {number}", cell)) for name, cell in zip(header, row)))
    return points


def _toml_points(p: Path, text: str) -> list[Point]:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{p}: not valid TOML ({err})") from None
    if set(data) - {"point"} or not isinstance(data.get("point", []), list):
        raise ValueError(f"{p}: expected [[point]] tables only")
    points = []
    for number, table in enumerate(data.get("point", []), start=1):
        flat = _flatten(table, "")
        for name, value in flat:
            check_parameter_path(name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{p}: point {number}: {name} = {value!r} is not a number")
        points.append(tuple((name, float(value)) for name, value in flat))
    return points


def _flatten(table: dict, prefix: str) -> list[tuple[str, object]]:
    # `clutch.hybrid.max_torque_nm = 150` in TOML nests; a quoted key stays dotted: both give the path
    out = []
    for key, value in table.items():
        if isinstance(value, dict):
            out += _flatten(value, f"{prefix}{key}.")
        else:
            out.append((f"{prefix}{key}", value))
    return out
