"""numba's on-disk cache for the package's compiled functions, invalidated by any change to the package.

numba keys a cached function on the content of the one source file that defines it. A compiled
function also holds the code of every compiled function it calls (the flow holds the physics, the
bound integrator holds the integrator and the flow), so a change to a callee in another file would
leave the caller's cached code stale. The locators here key every function of this package on the
content of all the package's source files instead: after any edit, upgrade or reinstall the first
run recompiles (and re-caches) everything. Functions outside the package keep numba's own locators.

Where the cache lives follows numba: ``NUMBA_CACHE_DIR`` if set, else the ``__pycache__`` folder
beside the source if it is writable, else numba's user-wide cache folder.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from numba.core import caching

PACKAGE_DIR = Path(__file__).resolve().parent


@functools.cache
def _stamp(root: Path, listing: tuple[tuple[str, int, int], ...]) -> str:
    digest = hashlib.sha256()
    for path, _, _ in listing:
        digest.update(Path(path).relative_to(root).as_posix().encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()


def package_stamp(root: Path = PACKAGE_DIR) -> str:
    """SHA-256 of the names and contents of the ``.py`` files under ``root``; read again only when a
    file's modification time or size changes, or a file comes or goes."""
    listing = tuple((str(path), path.stat().st_mtime_ns, path.stat().st_size) for path in sorted(root.rglob("*.py")))
    return _stamp(root, listing)


def _in_package(py_file: str) -> bool:
    return Path(py_file).resolve().is_relative_to(PACKAGE_DIR)


class _PackageStamp:
    """Mixin for numba's source-file locators: the stamp is the whole package's, not the file's."""

    def get_source_stamp(self):
        return package_stamp()

    @classmethod
    def from_function(cls, py_func, py_file):
        if not _in_package(py_file):
            return None
        return super().from_function(py_func, py_file)


class UserProvidedLocator(_PackageStamp, caching.UserProvidedCacheLocator):
    """In ``NUMBA_CACHE_DIR``."""


class InTreeLocator(_PackageStamp, caching.InTreeCacheLocator):
    """In ``__pycache__`` beside the source."""


class UserWideLocator(_PackageStamp, caching.UserWideCacheLocator):
    """In numba's user-wide cache folder (a read-only installation)."""


LOCATORS = (UserProvidedLocator, InTreeLocator, UserWideLocator)


def install() -> None:
    """Put the package locators ahead of numba's own (idempotent). It must run before the first
    ``njit(cache=True)`` decorator of the package executes: numba picks the locator then."""
    classes = caching.CacheImpl._locator_classes
    for locator in reversed(LOCATORS):
        if locator not in classes:
            classes.insert(0, locator)
