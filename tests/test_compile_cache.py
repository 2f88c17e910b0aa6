"""The on-disk compile cache: the package's compiled functions are cached under a stamp of the whole
package, so an edit to any module (a callee compiled into its callers) invalidates every entry, and
other code keeps numba's own locators."""

import importlib.util
import os
import shutil
import subprocess
import sys

import numba as nb
from numba.core import caching

import hybrid_hev.compile_cache as cc
from hybrid_hev.integrate import powertrain
from hybrid_hev.model import evaluate

# a new process: one simulation, then the cache misses and hits of the two entry points it called
_PROBE = """
import hybrid_hev as hh
from hybrid_hev.integrate import powertrain
from hybrid_hev.model import evaluate
hh.simulate("eudc", strategy="ice")
stats = [evaluate.stats, powertrain.advance.stats]
print(sum(sum(s.cache_misses.values()) for s in stats), *[sum(s.cache_hits.values()) for s in stats])
"""


def _probe() -> list[int]:
    # -P: the installed package, not the source tree (whose modes/ and cycles/ only the installer maps)
    out = subprocess.run([sys.executable, "-P", "-c", _PROBE], check=True, capture_output=True, text=True).stdout
    return [int(v) for v in out.split()[-3:]]


def test_a_new_process_loads_the_flow_and_the_integrator_from_the_cache():
    """The first probe fills the cache if it is empty; the second compiles nothing. A parameter or
    table type made anew in every process (a namedtuple class built at run time) fails this."""
    _probe()
    misses, flow_hits, integrator_hits = _probe()
    assert (misses, flow_hits, integrator_hits) == (0, 1, 1)


def _copy_of_package(tmp_path):
    root = tmp_path / "hybrid_hev"
    shutil.copytree(cc.PACKAGE_DIR, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def test_the_stamp_changes_when_a_callee_in_another_file_changes(tmp_path):
    root = _copy_of_package(tmp_path)
    before = cc.package_stamp(root)
    engine = root / "physics" / "engine.py"
    engine.write_text(engine.read_text().replace("return", "return 1.0 +", 1))
    assert cc.package_stamp(root) != before


def test_the_stamp_changes_when_a_module_is_added(tmp_path):
    root = _copy_of_package(tmp_path)
    before = cc.package_stamp(root)
    (root / "physics" / "extra.py").write_text("X = 1\n")
    assert cc.package_stamp(root) != before


def test_the_stamp_follows_contents_not_modification_times(tmp_path):
    root = _copy_of_package(tmp_path)
    before = cc.package_stamp(root)
    engine = root / "physics" / "engine.py"
    st = engine.stat()
    os.utime(engine, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    assert cc.package_stamp(root) == before


def test_the_package_functions_use_the_package_stamp():
    for dispatcher in (evaluate, powertrain.advance):
        locator = dispatcher._cache._impl.locator
        assert isinstance(locator, cc.LOCATORS)
        assert locator.get_source_stamp() == cc.package_stamp()


def test_functions_outside_the_package_keep_numbas_locators(tmp_path):
    path = tmp_path / "outside.py"
    path.write_text("def f(x):\n    return x + 1\n")
    spec = importlib.util.spec_from_file_location("outside", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    locator = caching.FunctionCache(module.f)._impl.locator
    assert not isinstance(locator, cc.LOCATORS)
    assert nb.njit(module.f)(1) == 2
