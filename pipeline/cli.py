"""Entry points of the Hydra apps, with start-up checks and one-line failures.

Before Hydra runs a stage, :func:`run` composes the config for every
combination of the command line's overrides (multirun sweeps included) and
validates it. Any error — an unknown figure, key or type, a bad value, a
comma sweep without ``-m``, a Hydra directory outside ``paths.outputs`` —
prints one line naming the key and exits with status 2 before anything is
computed or written. While a stage runs, :func:`guarded` turns what a user
can cause into one line and an exit code (:data:`EXIT_CODES`).
"""

from __future__ import annotations

import errno
import itertools
import signal
import sys
from contextlib import contextmanager
from pathlib import Path

from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import MissingConfigException
from omegaconf.errors import OmegaConfBaseException

from .analyses.base import OptionError
from .cluster import ClusterError
from .conf import ConfDirError, compose, conf_dir
from .spec import ConfigError, resolve
from .store import DamagedStore, StoreError

EXIT_BAD_CONFIG = 2
EXIT_DAMAGED_STORE = 3      # a store that does not read back as written (pipeline.store.DamagedStore)
EXIT_OUTPUTS = 4
EXIT_INTERRUPTED = 130
#: What a stage's exit status means.
EXIT_CODES = {0: "done", EXIT_BAD_CONFIG: "bad input (a config value, a measurement file, a missing store)",
              EXIT_DAMAGED_STORE: "a damaged store that could not be repaired (its data do not read back as written)",
              EXIT_OUTPUTS: "the outputs cannot be written (disk full, read-only or not permitted)",
              EXIT_INTERRUPTED: "interrupted (Ctrl-C); rerun the same command to resume"}
#: Hydra's own directories, which must stay inside paths.outputs.
HYDRA_DIRS = ("hydra.run.dir", "hydra.sweep.dir")


def _overrides(argv: list[str]) -> list[str]:
    return [a for a in argv if not a.startswith("-") and "=" in a and not a.lstrip("+~").startswith("hydra.")]


def _combinations(overrides: list[str]) -> list[list[str]]:
    parsed = OverridesParser.create().parse_overrides(overrides)
    choices = []
    for o in parsed:
        prefix = "+" if o.is_add() else ("++" if o.is_force_add() else ("~" if o.is_delete() else ""))
        if o.is_sweep_override():
            choices.append([f"{prefix}{o.key_or_group}={v}" for v in o.sweep_string_iterator()])
        else:
            choices.append([o.input_line])
    return [list(c) for c in itertools.product(*choices)]


def describe(exc: BaseException) -> str:
    """One line for a config error: the key that is wrong and what is wrong with it."""
    seen = exc
    while seen is not None:
        if isinstance(seen, ConfigError):
            return str(seen)
        if isinstance(seen, OmegaConfBaseException):
            key = getattr(seen, "full_key", None) or "config"
            msg = str(getattr(seen, "msg", seen)).splitlines()[0]
            return f"{key}: {msg}"
        seen = seen.__cause__ or seen.__context__
    first = str(exc).strip().splitlines()
    return first[0] if first else exc.__class__.__name__


def preflight(argv: list[str]) -> None:
    """Compose and validate every config the command line asks for; exit 2 on the first error."""
    overrides = _overrides(argv)
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
        combos = _combinations(overrides)
    except Exception as exc:
        fail(f"command line: {describe(exc)}")
    multirun = any(a in ("-m", "--multirun") for a in argv)
    for o in parsed:
        if o.is_sweep_override() and not multirun:
            fail(f"{o.key_or_group}: a comma list sweeps several values; add -m (multirun) to run each")
    _check_hydra_dirs(argv, combos)
    for combo in combos:
        try:
            resolve(compose(combo))
        except ConfDirError as exc:
            fail(str(exc))
        except Exception as exc:
            fail(_config_message(exc, combo))


def _config_message(exc: BaseException, combo: list[str]) -> str:
    if isinstance(exc, MissingConfigException):
        group = next((o.split("=")[0] for o in combo if o.split("=")[0] in str(exc)), None)
        options = [o for o in getattr(exc, "options", None) or [] if not o.endswith("_schema")]
        known = f"; known: {', '.join(sorted(options))}" if options else ""
        if group:
            value = next(o.split("=", 1)[1] for o in combo if o.split("=")[0] == group)
            return f"{group}: unknown {group} {value!r}{known}"
        return f"config: {str(exc).splitlines()[0]}"
    return describe(exc)


def _check_hydra_dirs(argv: list[str], combos: list[list[str]]) -> None:
    """A Hydra run or sweep directory given on the command line must lie inside paths.outputs."""
    given = {a.split("=", 1)[0].lstrip("+"): a.split("=", 1)[1] for a in argv
             if "=" in a and a.lstrip("+").split("=", 1)[0] in HYDRA_DIRS}
    for combo in combos[:1] if given else ():
        outputs = Path(str(compose(combo).paths.outputs)).resolve()
        for key, value in given.items():
            if not Path(value).resolve().is_relative_to(outputs):
                fail(f"{key}: must be inside paths.outputs ({outputs}); got {value}")


def fail(message: str, code: int = EXIT_BAD_CONFIG) -> None:
    print(f"error: {message}", file=sys.stderr)
    sys.exit(code)


@contextmanager
def guarded():
    """Run a stage: what a user can cause ends in one line and its exit code, never a traceback."""
    try:
        yield
    except DamagedStore as exc:       # written, but it does not read back as written
        fail(str(exc), EXIT_DAMAGED_STORE)
    except (ConfigError, OptionError, ConfDirError, ClusterError, StoreError) as exc:
        fail(str(exc))
    except KeyboardInterrupt:
        print("\ninterrupted; rerun the same command to resume", file=sys.stderr, flush=True)
        sys.exit(EXIT_INTERRUPTED)
    except OSError as exc:
        if exc.errno in (errno.ENOSPC, errno.EROFS, errno.EACCES, errno.EPERM, errno.EDQUOT):
            fail(f"{exc.filename or 'outputs'}: {exc.strerror}", EXIT_OUTPUTS)
        raise


def run(hydra_main) -> None:
    """Validate the command line, then hand it to the Hydra app ``hydra_main`` (which finds its
    configs where :func:`pipeline.conf.conf_dir` says)."""
    # Ctrl-C must stop a stage even when it was started with SIGINT ignored (inherited, e.g. from a
    # parent that ran a dask LocalCluster, or a background job): restore Python's handler
    signal.signal(signal.SIGINT, signal.default_int_handler)
    argv = sys.argv[1:]
    try:
        where = str(conf_dir())
    except ConfDirError as exc:
        fail(str(exc))
    if not any(a in ("--help", "-h", "--hydra-help", "--info", "--cfg", "-c") for a in argv):
        preflight(argv)
    sys.argv = [sys.argv[0], "--config-path", where, *argv]
    hydra_main()

