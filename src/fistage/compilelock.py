"""One compilation per kernel across processes that share numba's on-disk cache.

Every compiled kernel here is declared ``cache=True``: its machine code is kept beside the source
(``__pycache__``, or ``NUMBA_CACHE_DIR``) and loaded by any later process. numba does nothing about
processes that start at once on a cold cache — the workers of a local dask cluster, the two workers of the
test suite, a figure's stages — so each compiles every kernel it needs itself, the same minutes of CPU over
again. Worse, numba's cache is not safe for two processes saving *different* specialisations of one
function at the same moment: each reads the function's index, both give their object file the same
number, and the index can end up naming the other process's machine code.

:func:`install` wraps numba's ``Dispatcher.compile`` so that compiling (or loading) a cached function of
this package holds an exclusive lock on a file beside that function's cache entry. A process that needs a
kernel another one is compiling waits for it and then loads it from the cache; different kernels compile
side by side. The lock is taken inside numba's own (in-process) compiler lock, so threads of one process
cannot deadlock on it, and locks nest only along calls (a kernel compiling a kernel it calls), which
cannot form a cycle. Where the lock file cannot be made (a read-only cache), compilation goes on as
numba's own.

The same wrapper makes a cached kernel stale when any source file of its package changes
(:func:`package_stamp`). numba stamps a cache entry with the modification time and size of the
function's own file only, yet a kernel compiles in the functions it calls from other files (the lanes
inline vec4's exp and pow, every integrator the right-hand sides of ``kernels``): after a change there
alone, numba would go on loading the old machine code, and old numbers, without a word.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import sys
from contextlib import contextmanager
from functools import cache
from pathlib import Path

from numba.core import caching, dispatcher
from numba.core.compiler_lock import global_compiler_lock

#: modules whose cached functions compile under the lock (a test adds its own)
PREFIXES: tuple[str, ...] = ("fistage.",)

_original = dispatcher.Dispatcher.compile


def lock_path(disp) -> Path | None:
    """The lock file of a dispatcher's cache entry, or None when it is not cached (or not ours)."""
    cache = getattr(disp, "_cache", None)
    if cache is None or isinstance(cache, caching.NullCache):
        return None
    if not disp.py_func.__module__.startswith(PREFIXES):
        return None
    return Path(cache.cache_path) / f"{cache._impl.filename_base}.lock"


@contextmanager
def held(path: Path | None):
    """An exclusive lock on ``path`` for the block (nothing when None or when the file cannot be opened)."""
    fd = None
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError:
            fd = None
    try:
        if fd is not None:
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        if fd is not None:
            os.close(fd)                    # closing releases the lock


@cache
def package_stamp(package: str) -> str:
    """A digest of the contents of every ``.py`` file of the installed package ``package`` (its
    directory, recursively): a cached kernel of that package is valid only for the sources it was
    compiled from."""
    root = Path(sys.modules[package].__file__).parent
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        rel = f.relative_to(root)
        if any(part.startswith(".") for part in rel.parts):     # an editor's lock or backup file
            continue
        try:
            text = f.read_bytes()
        except OSError:                                         # a dangling link, an unreadable file
            text = b"unreadable"
        h.update(str(rel).encode() + b"\0" + text + b"\0")
    return h.hexdigest()


def _stamp(disp) -> None:
    """The stamp numba checks a dispatcher's cache index against: its own (kept aside the first time) with
    the package's digest. Called under numba's compiler lock, so threads cannot interleave here."""
    index = disp._cache._cache_file
    if not hasattr(index, "_numba_stamp"):
        index._numba_stamp = index._source_stamp
    index._source_stamp = (index._numba_stamp, package_stamp(disp.py_func.__module__.split(".")[0]))


def _compile(self, sig):
    path = lock_path(self)
    if path is None:
        return _original(self, sig)
    with global_compiler_lock:
        _stamp(self)
        with held(path):
            return _original(self, sig)


def install() -> None:
    """Compile this package's cached kernels under the lock (idempotent)."""
    dispatcher.Dispatcher.compile = _compile


def installed() -> bool:
    return dispatcher.Dispatcher.compile is _compile
