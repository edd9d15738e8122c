"""Entry points of the Hydra apps, with start-up checks.

Before Hydra runs a stage, :func:`run` composes the config for every
combination of the command line's overrides (multirun sweeps included) and
validates it. Any error — an unknown figure, key or type, a bad value —
prints one line naming the key and exits with status 2 before anything is
computed or written.
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")
EXIT_BAD_CONFIG = 2


def _overrides(argv: list[str]) -> list[str]:
    return [a for a in argv if not a.startswith("-") and "=" in a and not a.lstrip("+~").startswith("hydra.")]


def _combinations(overrides: list[str]) -> list[list[str]]:
    from hydra.core.override_parser.overrides_parser import OverridesParser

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
    from omegaconf.errors import OmegaConfBaseException

    from .config import ConfigError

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
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from .config import register, validate

    register()
    overrides = _overrides(argv)
    try:
        combos = _combinations(overrides)
    except Exception as exc:
        fail(f"command line: {describe(exc)}")
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
            for combo in combos:
                try:
                    validate(compose(config_name="config", overrides=combo))
                except Exception as exc:
                    fail(_config_message(exc, combo))
    finally:
        GlobalHydra.instance().clear()


def _config_message(exc: BaseException, combo: list[str]) -> str:
    from hydra.errors import MissingConfigException

    if isinstance(exc, MissingConfigException):
        group = next((o.split("=")[0] for o in combo if o.split("=")[0] in str(exc)), None)
        options = getattr(exc, "options", None)
        known = f"; known: {', '.join(sorted(options))}" if options else ""
        if group:
            value = next(o.split("=", 1)[1] for o in combo if o.split("=")[0] == group)
            return f"{group}: unknown {group} {value!r}{known}"
        return f"config: {str(exc).splitlines()[0]}"
    return describe(exc)


def fail(message: str) -> None:
    print(f"error: {message}", file=sys.stderr)
    sys.exit(EXIT_BAD_CONFIG)


def run(hydra_main) -> None:
    """Validate the command line, then hand it to the Hydra app ``hydra_main``."""
    argv = sys.argv[1:]
    if not any(a in ("--help", "-h", "--hydra-help", "--info", "--cfg", "-c") for a in argv):
        preflight(argv)
    hydra_main()


def task_overrides() -> list[str]:
    """The overrides of the running Hydra job (multirun: this job's own)."""
    from hydra.core.hydra_config import HydraConfig

    return list(HydraConfig.get().overrides.task)
