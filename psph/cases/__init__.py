"""Built-in cases: each module gives DEFAULTS (a nested dict of config
values over the built-in defaults), a DESCRIPTION, ``check(cfg)`` (the
case's own geometric rules, a ConfigError if broken) and ``build(cfg)``
(which checks first)."""
from __future__ import annotations

from types import ModuleType

from psph.errors import ConfigError


def registry() -> dict[str, ModuleType]:
    """Name -> case module (imported lazily: no import-time side effects)."""
    from psph.cases import dam_break, floating_body, hydrostatic

    return {"hydrostatic": hydrostatic, "dam_break": dam_break, "floating_body": floating_body}


def names() -> tuple[str, ...]:
    return tuple(registry())


def get(name: str) -> ModuleType:
    cases = registry()
    if name not in cases:
        raise ConfigError(f"unknown case {name!r}; built-in cases: {', '.join(cases)} "
                          f"(or give the path of a .toml case file)")
    return cases[name]
