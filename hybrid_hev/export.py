"""Writing results to files, atomically: a reader never sees a half-written file."""

from __future__ import annotations

import csv
import io
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .layout import X_SOC, X_W_E, X_W_IN, X_W_W

__all__ = ["check_writable", "check_directory", "write_atomic", "write_text_atomic", "events_csv", "trace_csv",
           "write_trace"]


def check_writable(path: str | Path) -> Path:
    """Fail early (before a run) if ``path`` cannot be written."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise OSError(f"{p}: is a directory; give a file name")
    if parent.exists() and not parent.is_dir():
        raise OSError(f"{p}: {parent} is a file, not a directory")
    if not parent.is_dir():
        raise OSError(f"{p}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise OSError(f"{p}: directory {parent} is not writable")
    return p


def check_directory(path: str | Path) -> Path:
    """Fail early (before a run) if files cannot be written into directory ``path`` (made if missing)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OSError(f"{p}: not a directory")
    existing = p if p.is_dir() else p.parent if str(p.parent) else Path(".")
    if not existing.is_dir():
        raise OSError(f"{p}: directory {existing} does not exist")
    if not os.access(existing, os.W_OK):
        raise OSError(f"{p}: directory {existing} is not writable")
    return p


def _umask() -> int:
    """The process's umask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_atomic(path: str | Path, write: Callable[[str], None], suffix: str = "") -> None:
    """Let ``write(temporary_path)`` fill a file beside ``path``, then rename it into place.

    ``suffix`` ends the temporary name, for writers that add their own extension (numpy's ``.npz``).
    The file gets the permissions a newly created file would (the temporary one is private).
    """
    p = check_writable(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=suffix, dir=p.parent if str(p.parent) else ".")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it into place."""
    write_atomic(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8", newline=""))


def events_csv(log, wheel_radius_m: float) -> str:
    """The event log as CSV: one row per event, key state values after the reset."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["t_s", "kind", "source", "target", "label", "guard", "energy_j", "energy_kind", "speed_kmh",
                "soc", "w_ice_rad_s", "w_in_rad_s", "slip_before_rad_s"])
    for e in log:
        w.writerow([f"{e.t:.9f}", e.kind, e.source, e.target, e.label, e.guard, f"{e.energy_j:.6g}", e.energy_kind,
                    f"{e.state[X_W_W] * wheel_radius_m * 3.6:.6g}", f"{e.state[X_SOC]:.8f}",
                    f"{e.state[X_W_E]:.6g}", f"{e.state[X_W_IN]:.6g}", f"{e.slip_before_rad_s:.6g}"])
    return out.getvalue()


def trace_csv(trace) -> str:
    """The trace as CSV, every column, units in the column names."""
    names = trace.columns
    data = np.column_stack([trace[c] for c in names])
    out = io.StringIO()
    np.savetxt(out, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    return out.getvalue()


def write_trace(path: str | Path, trace) -> None:
    """Write the trace as CSV, or as a compressed ``.npz`` when the name ends so."""
    if Path(path).suffix == ".npz":
        write_atomic(path, lambda tmp: np.savez_compressed(tmp, **{c: trace[c] for c in trace.columns}),
                     suffix=".npz")
    else:
        write_text_atomic(path, trace_csv(trace))
