"""A resumable store of finished runs: one JSON line per run, appended and synced as each finishes.

A crash (a killed process, a power cut) can at worst leave the last line torn. Loading skips a
torn line, and the next append starts on a fresh line, so no finished run is ever lost and a rerun
recomputes only what is missing.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..export import check_writable

__all__ = ["RunStore"]


class RunStore:
    """Records by run key, read from ``path`` (if it exists) and appended to it."""

    def __init__(self, path: str | Path):
        self.path = check_writable(path)
        self._records: dict[str, dict] = {}
        self.torn_lines = 0
        text = self.path.read_bytes() if self.path.exists() else b""
        for line in text.splitlines():
            try:
                record = json.loads(line)
                self._records[record["key"]] = record
            except (ValueError, KeyError, TypeError):
                self.torn_lines += 1
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        self._needs_newline = bool(text) and not text.endswith(b"\n")

    def __len__(self) -> int:
        return len(self._records)

    def __contains__(self, key: str) -> bool:
        return key in self._records

    def get(self, key: str) -> dict | None:
        return self._records.get(key)

    def add(self, record: dict) -> None:
        """Append ``record`` and sync it to disk before returning."""
        line = json.dumps(record, sort_keys=True) + "\n"
        if self._needs_newline:
            line = "\n" + line
            self._needs_newline = False
        data = memoryview(line.encode())
        while data:
            data = data[os.write(self._fd, data):]
        os.fsync(self._fd)
        self._records[record["key"]] = record

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> "RunStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
