"""Drive cycles: vehicle speed traces over time, bundled or read from CSV files.

A cycle CSV holds optional ``#`` comment lines, a header line naming the columns,
then one row per sample::

    # name: my route
    time_s,speed_kmh,grade
    0,0.0,0.0
    1,3.6,0.02

Columns: ``time_s`` (s), exactly one of ``speed_kmh``, ``speed_mps`` or
``speed_mph``, and optionally ``grade`` (rise over run, 0.02 = 2 %), in any order.

A comment ``# start: cold`` or ``# start: hot`` says whether the cycle starts with a cold engine and
catalyst (the catalyst converts only after its light-off time) or warm; without it, cold.
"""

from __future__ import annotations

import difflib
import functools
import math
import os
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

import numpy as np

__all__ = ["CycleError", "DriveCycle", "bundled_cycles", "load_cycle"]

_BUNDLED_PACKAGE = "hybrid_hev.cycles"
_MPS_PER_KMH = 1 / 3.6
_MPS_PER_MPH = 0.44704
_SPEED_COLUMNS = {"speed_kmh": _MPS_PER_KMH, "speed_mps": 1.0, "speed_mph": _MPS_PER_MPH}
_ACCEPTED_COLUMNS = ("time_s", *_SPEED_COLUMNS, "grade")
_MAX_ACCELERATION_MPS2 = 10.0
_MAX_SPEED_KMH = 300.0
_MAX_GRADE = 0.5


class CycleError(ValueError):
    """A drive cycle that cannot be found or whose file is malformed."""


@dataclass(frozen=True, eq=False)
class DriveCycle:
    """A speed trace, linear between samples.

    Arrays are read-only float64 copies; ``grade_rad`` is the road slope angle (rad).
    """

    name: str
    time_s: np.ndarray
    speed_mps: np.ndarray
    grade_rad: np.ndarray
    source: str
    header: tuple[str, ...]

    def __post_init__(self) -> None:
        for field in ("time_s", "speed_mps", "grade_rad"):
            array = np.array(getattr(self, field), dtype=np.float64, order="C")
            array.setflags(write=False)
            object.__setattr__(self, field, array)
        object.__setattr__(self, "header", tuple(self.header))
        shapes = (self.time_s.shape, self.speed_mps.shape, self.grade_rad.shape)
        if self.time_s.ndim != 1 or len(set(shapes)) != 1 or self.time_s.size < 2:
            raise CycleError(
                f"{self.source}: time_s, speed_mps and grade_rad have shapes {shapes}; "
                "they must be 1-D arrays of one common length of at least 2"
            )
        if np.any(np.diff(self.time_s) <= 0):
            raise CycleError(f"{self.source}: time_s is not strictly increasing; sort the samples")
        _start_condition(self.header, self.source)

    @property
    def cold_start(self) -> bool:
        """Whether the cycle starts with a cold engine and catalyst (``# start: cold``, the default)."""
        return _start_condition(self.header, self.source) == "cold"

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample (s)."""
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        """Distance driven, the trapezoidal integral of speed over time (m)."""
        mean_speeds = (self.speed_mps[1:] + self.speed_mps[:-1]) / 2
        return float(np.sum(mean_speeds * np.diff(self.time_s)))

    @property
    def distance_km(self) -> float:
        """Distance driven (km)."""
        return self.distance_m / 1000

    @property
    def max_speed_kmh(self) -> float:
        """Highest sampled speed (km/h)."""
        return float(self.speed_mps.max()) * 3.6

    @property
    def speed_kmh(self) -> np.ndarray:
        """Sampled speeds (km/h)."""
        return self.speed_mps * 3.6

    def repeated(self, times: int) -> DriveCycle:
        """The cycle driven ``times`` times back to back, named ``NAME_xTIMES``; each repeat starts one
        first-sample interval (s) after the previous one ends. The cycle must end at its start speed."""
        if not (isinstance(times, int) and times >= 1):
            raise CycleError(f"{self.name}: the number of repeats must be a whole number of at least 1, got {times}")
        if times == 1:
            return self
        if self.speed_mps[-1] != self.speed_mps[0]:
            raise CycleError(f"{self.name}: cannot be repeated back to back: it ends at {self.speed_mps[-1] * 3.6:g} "
                             f"km/h but starts at {self.speed_mps[0] * 3.6:g} km/h")
        period = self.time_s[-1] - self.time_s[0] + (self.time_s[1] - self.time_s[0])
        return DriveCycle(f"{self.name}_x{times}",
                          np.concatenate([self.time_s + k * period for k in range(times)]),
                          np.tile(self.speed_mps, times), np.tile(self.grade_rad, times),
                          f"{self.source} x {times}", self.header)

    def speed_at(self, t):
        """Speed (m/s) at time(s) ``t`` (s), linear between samples, held at the end values outside."""
        return np.interp(t, self.time_s, self.speed_mps)

    def acceleration_at(self, t):
        """Acceleration (m/s^2) at time(s) ``t`` (s): the slope of the segment containing ``t``.

        At a sample time this is the slope of the following segment, at the last sample the
        slope of the last segment, and 0 outside the cycle, where the speed is held.
        """
        t = np.asarray(t, dtype=np.float64)
        slopes = np.diff(self.speed_mps) / np.diff(self.time_s)
        segment = np.clip(np.searchsorted(self.time_s, t, side="right") - 1, 0, slopes.size - 1)
        outside = (t < self.time_s[0]) | (t > self.time_s[-1])
        return np.where(outside, 0.0, slopes[segment])[()]


def bundled_cycles() -> list[str]:
    """Names of the cycles shipped with the package, sorted."""
    return sorted(
        Path(entry.name).stem
        for entry in files(_BUNDLED_PACKAGE).iterdir()
        if entry.name.endswith(".csv")
    )


def load_cycle(name_or_path: str | os.PathLike) -> DriveCycle:
    """Load a bundled cycle by name (case-insensitive, e.g. ``"udds"``) or a cycle CSV by path."""
    if isinstance(name_or_path, str) and _is_bare_name(name_or_path):
        return _load_bundled(name_or_path)
    path = Path(name_or_path)
    label = os.fspath(name_or_path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise CycleError(
            f"{label}: file not found; check the path, or give a bundled cycle name "
            f"({', '.join(bundled_cycles())})"
        ) from None
    except UnicodeDecodeError:
        raise CycleError(f"{label}: not UTF-8 text; save the file as a UTF-8 CSV") from None
    except OSError as error:
        raise CycleError(f"{label}: cannot be read ({error.strerror}); give a readable CSV file") from None
    return _parse(text, name=path.stem, source=label)


def _is_bare_name(name: str) -> bool:
    separators = {"/", "\\", os.sep, os.altsep} - {None}
    return not any(separator in name for separator in separators) and not name.lower().endswith(".csv")


def _load_bundled(name: str) -> DriveCycle:
    names = bundled_cycles()
    key = name.lower()
    if key not in names:
        close = difflib.get_close_matches(key, names, n=1)
        suggestion = f"did you mean '{close[0]}'? " if close else ""
        raise CycleError(
            f"unknown cycle '{name}': {suggestion}bundled cycles: {', '.join(names)}; "
            "or give a path to a CSV file"
        )
    return _parsed_bundled(key)


@functools.cache
def _parsed_bundled(key: str) -> DriveCycle:
    """The bundled cycle ``key``, parsed once per process (a DriveCycle is immutable)."""
    text = files(_BUNDLED_PACKAGE).joinpath(f"{key}.csv").read_text(encoding="utf-8")
    return _parse(text, name=key, source=f"bundled:{key}")


def _parse(text: str, name: str, source: str) -> DriveCycle:
    """Parse cycle CSV text; ``source`` names the file in error messages."""
    header: list[str] = []
    columns: dict[str, int] | None = None
    header_line = 0
    rows: list[tuple[int, list[float]]] = []
    for line_number, line in enumerate(text.split("\n"), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            if columns is None:
                comment = stripped[1:]
                header.append(comment[1:] if comment.startswith(" ") else comment)
            continue
        cells = [cell.strip() for cell in stripped.split(",")]
        if columns is None:
            columns = _parse_header(cells, source, line_number)
            header_line = line_number
            continue
        rows.append((line_number, _parse_row(cells, columns, source, line_number)))

    if columns is None:
        raise CycleError(
            f"{source}: no header line; add a line naming the columns, e.g. 'time_s,speed_kmh', "
            "before the data"
        )
    if len(rows) < 2:
        raise CycleError(
            f"{source}: found {len(rows)} data rows after the header on line {header_line}; "
            "a cycle needs at least 2 samples"
        )

    speed_column = next(column for column in columns if column in _SPEED_COLUMNS)
    values = np.array([row for _, row in rows])
    time_s = values[:, columns["time_s"]]
    speed = values[:, columns[speed_column]]
    grade = values[:, columns["grade"]] if "grade" in columns else np.zeros(len(rows))
    speed_mps = speed * _SPEED_COLUMNS[speed_column]
    _check_samples([line for line, _ in rows], time_s, speed, speed_column, grade, source)
    return DriveCycle(
        name=name,
        time_s=time_s,
        speed_mps=speed_mps,
        grade_rad=np.arctan(grade),
        source=source,
        header=tuple(header),
    )


def _start_condition(header: tuple[str, ...], source: str) -> str:
    """'cold' or 'hot', from the header's ``start:`` comment; 'cold' without one."""
    starts = [h.split(":", 1)[1].split()[:1] for h in header if h.lower().startswith("start:")]
    if len(starts) > 1 or any(s not in (["cold"], ["hot"]) for s in starts):
        raise CycleError(f"{source}: the 'start:' comment must appear at most once and say 'cold' or 'hot'")
    return starts[0][0] if starts else "cold"


def _parse_header(cells: list[str], source: str, line_number: int) -> dict[str, int]:
    """Map column names to cell indices, or raise for a header that is not usable."""
    where = f"{source} line {line_number}"
    accepted = ", ".join(_ACCEPTED_COLUMNS)
    if len(cells) == 1 and (";" in cells[0] or "\t" in cells[0]):
        raise CycleError(
            f"{where}: header '{cells[0]}' is not comma-separated; the delimiter must be a comma"
        )
    if all(_is_number(cell) for cell in cells):
        raise CycleError(
            f"{where}: found data '{','.join(cells)}' where the header was expected; "
            "add a header line such as 'time_s,speed_kmh' before the data"
        )
    for cell in cells:
        if cell not in _ACCEPTED_COLUMNS:
            raise CycleError(f"{where}: unknown column '{cell}'; accepted columns are {accepted}")
        if cells.count(cell) > 1:
            raise CycleError(f"{where}: duplicated column '{cell}'; name each column once")
    if "time_s" not in cells:
        raise CycleError(f"{where}: header has no 'time_s' column; add the time in seconds as 'time_s'")
    speeds = [cell for cell in cells if cell in _SPEED_COLUMNS]
    if len(speeds) != 1:
        found = f"{len(speeds)} speed columns ({', '.join(speeds)})" if speeds else "no speed column"
        raise CycleError(
            f"{where}: header has {found}; give exactly one of {', '.join(_SPEED_COLUMNS)}"
        )
    return {cell: index for index, cell in enumerate(cells)}


def _parse_row(cells: list[str], columns: dict[str, int], source: str, line_number: int) -> list[float]:
    """Convert one data row to floats in header order, or raise naming the bad cell."""
    where = f"{source} line {line_number}"
    if len(cells) != len(columns):
        raise CycleError(
            f"{where}: expected {len(columns)} cells ({', '.join(columns)}), found {len(cells)}; "
            "give one value per header column"
        )
    values = []
    for column, cell in zip(columns, cells):
        try:
            value = float(cell)
        except ValueError:
            raise CycleError(
                f"{where}: {column} value '{cell}' is not a number; use decimal numbers such as 12.5"
            ) from None
        if not math.isfinite(value):
            raise CycleError(f"{where}: {column} value '{cell}' is not finite; give a finite number")
        values.append(value)
    return values


def _check_samples(
    line_numbers: list[int],
    time_s: np.ndarray,
    speed: np.ndarray,
    speed_column: str,
    grade: np.ndarray,
    source: str,
) -> None:
    """Raise for the first sample, in file order, that is out of order or physically implausible.

    ``speed`` is in the unit of ``speed_column``; ``grade`` is rise over run.
    """
    speed_mps = speed * _SPEED_COLUMNS[speed_column]
    for i, line_number in enumerate(line_numbers):
        where = f"{source} line {line_number}"
        t = time_s[i]
        if i == 0 and t < 0:
            raise CycleError(f"{where}: first time {t} s is negative; times must start at >= 0 s")
        if i > 0 and t <= time_s[i - 1]:
            raise CycleError(
                f"{where}: time {t} s is not after the previous {time_s[i - 1]} s; "
                "times must be strictly increasing"
            )
        if speed[i] < 0:
            raise CycleError(f"{where}: {speed_column} value {speed[i]} is negative; speeds must be >= 0")
        if speed_mps[i] > _MAX_SPEED_KMH * _MPS_PER_KMH:
            raise CycleError(
                f"{where}: {speed_column} value {speed[i]} ({speed_mps[i] * 3.6:.1f} km/h) is above "
                f"{_MAX_SPEED_KMH:g} km/h; check that the data are in the unit of column {speed_column}"
            )
        if abs(grade[i]) > _MAX_GRADE:
            raise CycleError(
                f"{where}: grade {grade[i]} exceeds {_MAX_GRADE:g} in magnitude; "
                "grade is a fraction, rise over run (0.02 = 2 %), not a percentage"
            )
        if i > 0:
            acceleration = (speed_mps[i] - speed_mps[i - 1]) / (t - time_s[i - 1])
            if abs(acceleration) > _MAX_ACCELERATION_MPS2:
                raise CycleError(
                    f"{where}: acceleration {acceleration:.3g} m/s^2 between t = {time_s[i - 1]} s "
                    f"and t = {t} s exceeds {_MAX_ACCELERATION_MPS2:g} m/s^2 in magnitude; "
                    f"check the time column and the unit of column {speed_column}"
                )


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True
