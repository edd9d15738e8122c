"""Processes sharing numba's cache compile a kernel once: one compiles, the others wait and load it."""

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import fistage
from fistage import compilelock, kernels

KERNEL = """
from numba import njit


@njit(cache=True)
def f(x):
    return x + 1.0


@njit(cache=True)
def g(x):
    return 2.0 * f(x)
"""

# a process that uses the lock on a kernel module of its own (lockmod), in the cache it is given
PROLOGUE = """
import json, sys, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from fistage import compilelock
compilelock.PREFIXES = ("lockmod",)
import lockmod
"""

HOLDER = PROLOGUE + """
print(lockmod.g(1.0), flush=True)            # compiled here, saved to the cache: g and the f it calls
with compilelock.held(compilelock.lock_path(lockmod.f)):
    print("locked", flush=True)
    while not Path(sys.argv[2]).exists():
        time.sleep(0.02)
"""

WAITER = PROLOGUE + """
from numba import njit
njit(lambda x: x)(1.0)                       # numba's own start-up (LLVM), outside the time watched
print("calling", flush=True)
value = lockmod.f(1.0)
print(json.dumps({"value": value, "hits": sum(lockmod.f.stats.cache_hits.values()),
                  "misses": sum(lockmod.f.stats.cache_misses.values())}), flush=True)
"""


def _start(script: str, tmp: Path, *args: str) -> subprocess.Popen:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp / "cache")}
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(script), str(tmp), *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_importing_the_package_installs_the_lock():
    assert compilelock.installed() and fistage.compilelock is compilelock


def test_a_process_needing_a_kernel_another_holds_waits_for_it_then_loads_it_from_the_cache(tmp_path):
    (tmp_path / "lockmod.py").write_text(KERNEL)
    release = tmp_path / "release"
    holder = _start(HOLDER, tmp_path, str(release))
    try:
        assert holder.stdout.readline().strip() == "4.0"
        assert holder.stdout.readline().strip() == "locked"
        waiter = _start(WAITER, tmp_path)
        assert waiter.stdout.readline().strip() == "calling"
        time.sleep(1.5)                              # loading a cached kernel takes well under a second
        assert waiter.poll() is None, "the waiter went on while the kernel's lock was held: " + waiter.stderr.read()
        release.touch()
        out, err = waiter.communicate(timeout=120)
        assert waiter.returncode == 0, err
        assert json.loads(out) == {"value": 2.0, "hits": 1, "misses": 0}     # loaded, not compiled again
    finally:
        release.touch()
        holder.communicate(timeout=60)
    assert holder.returncode == 0


def test_only_this_packages_cached_kernels_take_the_lock(tmp_path):
    from numba import njit

    @njit(cache=False)
    def h(x):
        return x * 3

    assert compilelock.lock_path(h) is None and h(2) == 6            # not cached
    path = compilelock.lock_path(kernels.rhs)                       # one of ours: its lock beside its cache entry
    assert path.parent == Path(kernels.rhs._cache.cache_path) and path.name.startswith("kernels.rhs-")


STALE_A = """
from numba import njit

from .b import g


@njit(cache=True)
def f(x):
    return 2.0 * g(x)
"""

STALE_RUN = """
import sys
sys.path.insert(0, sys.argv[1])
from fistage import compilelock
compilelock.PREFIXES = ("stalepkg.",)
if sys.argv[2] == "numba-alone":
    compilelock._stamp = lambda disp: None
from stalepkg import a
print(a.f(1.0), sum(a.f.stats.cache_hits.values()))
"""


def _stale_package(root: Path, add: float) -> None:
    (root / "stalepkg").mkdir(exist_ok=True)
    (root / "stalepkg" / "__init__.py").write_text("")
    (root / "stalepkg" / "a.py").write_text(STALE_A)
    (root / "stalepkg" / "b.py").write_text(f"from numba import njit\n\n\n@njit(cache=True)\ndef g(x):\n"
                                            f"    return x + {add}\n")


def _run_stale(root: Path, mode: str) -> tuple[float, int]:
    p = _start(STALE_RUN, root, mode)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    value, hits = out.split()
    return float(value), int(hits)


def test_a_cached_kernel_is_compiled_again_when_a_file_it_calls_into_changes(tmp_path):
    """f (in a.py) calls g (in b.py); only b.py changes. numba's own stamp (a.py's time and size) goes on
    loading f's old machine code, the old value; with the package's digest in the stamp, f is compiled again."""
    for mode, after in (("numba-alone", (4.0, 1)), ("package-stamp", (6.0, 0))):
        root = tmp_path / mode
        root.mkdir()
        _stale_package(root, 1.0)
        assert _run_stale(root, mode) == (4.0, 0)          # compiled and cached
        assert _run_stale(root, mode) == (4.0, 1)          # loaded from the cache
        _stale_package(root, 2.0)                          # g changes; a.py is untouched
        assert _run_stale(root, mode) == after, mode
        if mode == "package-stamp":
            assert _run_stale(root, mode) == (6.0, 1)      # and the new code is cached in its turn
