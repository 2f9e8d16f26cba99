"""Turning CLI arguments into a validated Config (no MPI here)."""
from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

from psph import cases
from psph.config import Config, build_config, check_names, merge, printable, show
from psph.config_text import parse_override, read_toml_file
from psph.errors import ConfigError


def case_source(case_arg: str) -> tuple[str, dict]:
    """(case name, values from the case file) for a built-in name or a TOML path."""
    if case_arg in cases.names():
        return case_arg, {}
    path = Path(case_arg)
    if path.suffix == ".toml" or _probe(path.exists):
        if not _probe(path.is_file):
            what = "is not a regular file" if _probe(path.exists) else "does not exist"
            raise ConfigError(f"case file {printable(str(path))} {what}")
        values = read_toml_file(path)
        name = values.get("case")
        if not isinstance(name, str) or name not in cases.names():
            raise ConfigError(f"case file {printable(str(path))}: case = {show(name)}: the top-level key "
                              f"'case' must name a built-in case ({', '.join(cases.names())})")
        try:  # a misspelt name in the file names the file (the same in a --set names no file)
            check_names(values)
        except ConfigError as exc:
            raise ConfigError(f"case file {printable(str(path))}: {exc}") from None
        return name, values
    cases.get(case_arg)  # raises the 'unknown case' error
    raise AssertionError("unreachable")


def _probe(test) -> bool:
    """``path.exists`` / ``path.is_file``; False for a path the system refuses
    to look at (e.g. a name too long)."""
    try:
        return test()
    except OSError:
        return False


def config_from_args(args: argparse.Namespace) -> Config:
    """Layers: class defaults < case defaults < case file < --set < options."""
    name, file_values = case_source(args.case)
    raw = merge({"case": name}, cases.get(name).DEFAULTS)
    raw = merge(raw, file_values)
    for text in args.set or []:
        raw = merge(raw, parse_override(text))
    options = {("numerics", "dx"): args.dx, ("run", "end_time"): args.end_time,
               ("run", "max_steps"): args.max_steps}
    for (section, key), value in options.items():
        if value is not None:
            raw = merge(raw, {section: {key: value}})
    return _validated(raw)


# What a restart may change: when and how long to run, checkpointing, the
# decomposition.  Everything else is the checkpointed run's physics and output
# schedule; changing it would not continue that run.
RESTART_MUTABLE = {"run": ("end_time", "max_steps"),
                   "output": ("checkpoint_every", "checkpoint_seconds", "checkpoint_keep"),
                   "parallel": ("rebalance_threshold", "boundary_weight")}


def config_for_restart(args: argparse.Namespace, checkpoint_config: str) -> Config:
    """The checkpoint's configuration (TOML text) with the overrides a
    restart allows (--end-time, --max-steps, --set of RESTART_MUTABLE keys)."""
    if args.case is not None:
        raise ConfigError(f"give either a case or --restart, not both (case {printable(args.case)!r})")
    if args.dx is not None:
        raise ConfigError("--dx cannot change on restart (the checkpoint fixes the particles)")
    try:
        raw = tomllib.loads(checkpoint_config)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"the checkpoint's config is not valid TOML: {printable(str(exc))}") from None
    for text in args.set or []:
        override = parse_override(text)
        (section, values), = override.items()
        (key, _), = values.items()
        if key not in RESTART_MUTABLE.get(section, ()):
            allowed = ", ".join(f"{s}.{k}" for s, keys in RESTART_MUTABLE.items() for k in keys)
            raise ConfigError(f"--set {printable(text)}: {section}.{key} cannot change on restart; "
                              f"allowed: {allowed}")
        raw = merge(raw, override)
    for key, value in (("end_time", args.end_time), ("max_steps", args.max_steps)):
        if value is not None:
            raw = merge(raw, {"run": {key: value}})
    return _validated(raw)


def _validated(raw: dict) -> Config:
    """The Config of ``raw``, checked by the config's rules and by its case's
    own (the geometry), so that --show-config refuses what a run would."""
    cfg = build_config(raw, cases.names())
    cases.get(cfg.case).check(cfg)
    return cfg
