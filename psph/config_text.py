"""Configuration as text: TOML case files and ``--set`` overrides in, the
effective configuration out as TOML (for the log and the result file).
Every problem with the input text is a :class:`~psph.errors.ConfigError`."""
from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import Any

from psph.config import SECTIONS, Config, printable, show, unread_settings
from psph.errors import ConfigError

MAX_CASE_FILE_BYTES = 32 * 1024  # case files are a few hundred bytes
MAX_OVERRIDE_CHARS = 1000


def _loads(text: str) -> dict:
    """``tomllib.loads``; every failure is a ValueError with a one-line message
    (TOMLDecodeError for bad syntax)."""
    try:
        return tomllib.loads(text)
    except RecursionError:
        raise ValueError("arrays or tables nested too deeply") from None
    except tomllib.TOMLDecodeError:
        raise
    except ValueError:  # int() refuses more than sys.get_int_max_str_digits() digits
        raise ValueError("an integer with too many digits") from None


def read_toml_file(path: str | Path) -> dict:
    """Read a TOML case file; any problem is a ConfigError naming the file."""
    p = Path(path)
    shown = printable(str(p))
    try:
        with p.open("rb") as fh:
            data = fh.read(MAX_CASE_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read case file {shown}: {printable(str(exc.strerror or exc))}") from None
    if len(data) > MAX_CASE_FILE_BYTES:
        raise ConfigError(f"case file {shown} is larger than {MAX_CASE_FILE_BYTES} bytes")
    try:
        return _loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"case file {shown} is not UTF-8 text (byte {exc.start})") from None
    except ValueError as exc:
        raise ConfigError(f"case file {shown} is not valid TOML: {printable(str(exc))}") from None


def parse_override(text: str) -> dict:
    """``section.key=value`` -> ``{section: {key: value}}``; value parsed as TOML.

    A value that is not a TOML literal is taken as a bare string, so
    ``--set density.correction=paei`` works without quotes.
    """
    if len(text) > MAX_OVERRIDE_CHARS:
        raise ConfigError(f"--set {show(text)}: longer than {MAX_OVERRIDE_CHARS} characters")
    if "=" not in text:
        raise ConfigError(f"--set {show(text)}: expected section.key=value")
    dotted, value_text = (s.strip() for s in text.split("=", 1))
    parts = dotted.split(".")
    if len(parts) != 2 or not all(parts):
        raise ConfigError(f"--set {show(text)}: the key must be section.key, e.g. numerics.dx")
    try:
        doc = _loads(f"v = {value_text}")
    except tomllib.TOMLDecodeError:
        doc = {"v": value_text}
    except ValueError as exc:
        raise ConfigError(f"--set {show(text)}: {exc}") from None
    if list(doc) != ["v"]:  # e.g. 'numerics.dx=0.01\nrun.end_time=9'
        raise ConfigError(f"--set {show(text)}: the value must be a single TOML value")
    return {parts[0]: {parts[1]: doc["v"]}}


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, int):
        return str(v)
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_toml(cfg: Config) -> str:
    """The effective configuration as TOML text (read back by :func:`tomllib`);
    a comment marks each section or key that this configuration does not read."""
    unread = unread_settings(cfg)

    def note(name: str) -> str:
        return f"  # {unread[name]}" if name in unread else ""

    lines = [f"case = {_toml_value(cfg.case)}"]
    for name in SECTIONS:
        section = getattr(cfg, name)
        lines.append(f"\n[{name}]{note(name)}")
        for f in dataclasses.fields(section):
            lines.append(f"{f.name} = {_toml_value(getattr(section, f.name))}{note(f'{name}.{f.name}')}")
    return "\n".join(lines) + "\n"
