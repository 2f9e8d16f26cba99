"""Case configuration: TOML -> frozen, validated dataclasses.

A configuration is assembled in layers, later ones winning:
built-in defaults < the case's defaults < the case file < ``--set`` overrides
< dedicated CLI options (``--dx``, ``--end-time``, ...).  Every value is
checked for its type and range; an unknown section or key, a wrong type or a
bad value is a :class:`~psph.errors.ConfigError` naming the key, the value and
what is allowed.  Reading TOML and writing the effective configuration back
as TOML (for the log and the result file) are in :mod:`psph.config_text`;
the sections' dataclasses, with each field's default and rule, are in
:mod:`psph.config_schema` and re-exported here.
"""
from __future__ import annotations

import dataclasses
import math
import reprlib
import sys
from typing import Any, Iterable, Mapping

from psph.config_schema import (SECTIONS, BodyConfig, Config, DensityConfig, FluidConfig, GateConfig,
                                 GuardConfig, NumericsConfig, OutputConfig, ParallelConfig, RunConfig,
                                 TankConfig)
from psph.errors import ConfigError
from psph.physics.support import VISCOUS_DT_FACTOR, support_layers

__all__ = ["SECTIONS", "BodyConfig", "Config", "DensityConfig", "FluidConfig", "GateConfig",
           "GuardConfig", "NumericsConfig", "OutputConfig", "ParallelConfig", "RunConfig",
           "TankConfig", "MAX_FRAMES", "MAX_PARTICLES", "MAX_STEPS", "build_config", "check_names",
           "is_whole_spacings",
           "max_particles", "merge", "printable", "show", "unread_settings", "wall_layer_count"]


# ---------------------------------------------------------------- validation

MAX_PARTICLES = 20_000_000  # a run beyond this would not fit in memory anyway
_INT64 = 2 ** 63

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlong = 40
_REPR.maxlevel = 2


def printable(text: str) -> str:
    """``text`` with every non-printable character (newline, tab, ...) escaped: one line."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def show(value: Any) -> str:
    """A short one-line repr of a value for an error message."""
    try:
        return printable(_REPR.repr(value))
    except (ValueError, RecursionError):  # an int too long to print, a too deep structure
        return f"<{type(value).__name__}>"


def _name(key: Any) -> str:
    """A section, key or file name for an error message (shortened, one line)."""
    text = str(key)
    if len(text) > 60:
        text = f"{text[:28]}...{text[-28:]}"
    return printable(text)


def _type_name(tp: Any) -> str:
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false"}[tp]


def _check_value(key: str, f: dataclasses.Field, value: Any) -> Any:
    """Return ``value`` converted to the field's type, or raise ConfigError."""
    tp = {"float": float, "int": int, "str": str, "bool": bool}[f.type]
    ok = (isinstance(value, bool) if tp is bool else
          isinstance(value, int) and not isinstance(value, bool) if tp is int else
          isinstance(value, (int, float)) and not isinstance(value, bool) if tp is float else
          isinstance(value, str))
    if not ok:
        raise ConfigError(f"{key} = {show(value)}: expected {_type_name(tp)}")
    given = value
    if tp is int and not -_INT64 <= value < _INT64:
        raise ConfigError(f"{key} = {show(given)}: expected a 64-bit integer")
    if tp is float:
        try:
            value = float(value)
        except OverflowError:  # an integer beyond the float range
            value = math.inf
        if not math.isfinite(value):
            raise ConfigError(f"{key} = {show(given)}: expected a finite number")
    md = f.metadata
    if md.get("choices") and value not in md["choices"]:
        allowed = ", ".join(repr(c) for c in md["choices"])
        raise ConfigError(f"{key} = {show(given)}: allowed values are {allowed}")
    for rule, test, word in (("gt", lambda v, b: v > b, ">"), ("ge", lambda v, b: v >= b, ">="),
                             ("le", lambda v, b: v <= b, "<=")):
        bound = md.get(rule)
        if bound is not None and not test(value, bound):
            raise ConfigError(f"{key} = {show(given)}: must be {word} {bound}")
    return value


def _build_section(name: str, cls: type, values: Mapping[str, Any]) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    if not isinstance(values, Mapping):
        raise ConfigError(f"[{name}] must be a table, got {show(values)}")
    kwargs = {}
    for key, value in values.items():
        if key not in fields:
            raise _unknown_key(name, key, fields)
        kwargs[key] = _check_value(f"{name}.{key}", fields[key], value)
    return cls(**kwargs)


MAX_FRAMES = 100_000  # frames per run: each is a full copy of the particles
# time steps per run: 10^9 steps of even the hydrostatic case's 2,026
# particles take about 6 days at the benchmark's 0.25 us per particle-step
MAX_STEPS = 1_000_000_000


# Settings read only when another setting has one of some values; a value
# other than the default anywhere else would be ignored without a word.
# Keys are "section" (all its keys) or "section.key"; values name the
# selecting setting ("case" or "section.key") and the values that read it.
READ_ONLY_WHEN: dict[str, tuple[str, tuple[Any, ...]]] = {
    "body": ("case", ("floating_body",)),
    "gate": ("case", ("dam_break",)),
    "density.every": ("density.correction", ("paei", "shepard")),
    "density.paei_half_width": ("density.correction", ("paei",)),
    "density.paei_boundary": ("density.correction", ("paei",)),
    "density.paei_fit": ("density.correction", ("paei",)),
    "density.delta": ("density.correction", ("delta",)),
    "fluid.c0_factor": ("fluid.c0", (0.0,)),  # c0 > 0 is used as given
}


def _setting(cfg: Config, name: str) -> Any:
    section, _, key = name.partition(".")
    return getattr(getattr(cfg, section), key) if key else getattr(cfg, section)


def unread_settings(cfg: Config) -> dict[str, str]:
    """The entries of READ_ONLY_WHEN that this configuration does not read,
    each with the reason, e.g. ``{"gate": "read only with case = 'dam_break'"}``."""
    out = {}
    for name, (selector, reading) in READ_ONLY_WHEN.items():
        if _setting(cfg, selector) not in reading:
            out[name] = f"read only with {selector} = {' or '.join(show(v) for v in reading)}"
    return out


def _check_unread_settings(cfg: Config) -> None:
    """Refuse a value (other than the default) that this configuration would not read."""
    for name, why in unread_settings(cfg).items():
        section, _, only = name.partition(".")
        selector = READ_ONLY_WHEN[name][0]
        given, default = getattr(cfg, section), SECTIONS[section]()
        for key in (only,) if only else [f.name for f in dataclasses.fields(given)]:
            value = getattr(given, key)
            if value != getattr(default, key):
                raise ConfigError(f"{section}.{key} = {show(value)} is {why}, and "
                                  f"{selector} = {show(_setting(cfg, selector))} would ignore it")


def is_whole_spacings(length: float, dx: float) -> bool:
    """Whether ``length`` is a whole number of spacings dx (to 1e-6 relative:
    a/40 = 0.0036499999999999996 divides a = 0.146)."""
    n = length / dx
    return abs(n - round(n)) <= 1e-6 * max(1.0, n)


def _check_whole_spacings(t: "TankConfig", dx: float) -> None:
    """The water block is a lattice of whole spacings: its particles (each of
    volume dx^2) fill water_width x water_depth exactly, so the references
    (the hydrostatic p = rho0 g (H - y), the dam break's column a x 2a) are
    those of the water the run has.  A fraction of a spacing was rounded:
    up, the block overfilled the tank (its last column on the wall's face:
    the water leaked into the wall) or stood above water_depth; down, it
    fell short of it."""
    for key, length in (("water_width", t.water_width), ("water_depth", t.water_depth)):
        if not is_whole_spacings(length, dx):
            n = length / dx
            lo, hi = math.floor(n), math.ceil(n)
            raise ConfigError(f"numerics.dx = {dx:g} does not divide tank.{key} = {length:g} "
                              f"({n:.4f} spacings): the water block must be a whole number of "
                              f"particles across; e.g. dx = {length / hi:.6g} or {length / lo:.6g}")


def _check_consistency(cfg: Config) -> None:
    _check_unread_settings(cfg)
    t, dx = cfg.tank, cfg.numerics.dx
    if t.water_width > t.width:
        raise ConfigError(f"tank.water_width = {t.water_width} exceeds tank.width = {t.width}")
    if t.water_depth > t.height:
        raise ConfigError(f"tank.water_depth = {t.water_depth} exceeds tank.height = {t.height}")
    if dx * 4 > min(t.water_width, t.water_depth):
        raise ConfigError(f"numerics.dx = {dx} is too coarse: the water block must be at least "
                          f"4 particles across (dx <= {min(t.water_width, t.water_depth) / 4:g})")
    if min(t.width, t.height) / dx > 20000:
        raise ConfigError(f"numerics.dx = {dx} is too fine for this tank (more than 20000 particles across)")
    _check_whole_spacings(t, dx)
    _check_wall_layers(cfg.numerics)
    _check_paei_element(cfg)
    g = cfg.guard
    if g.density_min >= g.density_max:
        raise ConfigError(f"guard.density_min = {g.density_min:g} must be below guard.density_max = {g.density_max:g}")
    frames = cfg.run.end_time / cfg.output.interval
    if frames > MAX_FRAMES:
        raise ConfigError(f"output.interval = {cfg.output.interval:g}: {frames:.3g} frames to "
                          f"run.end_time = {cfg.run.end_time:g} s; at most {MAX_FRAMES} allowed")
    n = max_particles(cfg)
    if n > MAX_PARTICLES:
        raise ConfigError(f"numerics.dx = {dx} (numerics.wall_layers = {cfg.numerics.wall_layers}) gives up to "
                          f"{n:.3g} particles in this tank; at most {MAX_PARTICLES} are allowed")
    b = cfg.c0 * cfg.c0 * cfg.fluid.rho0 / cfg.fluid.gamma
    if not 0 < b < math.inf:
        raise ConfigError(f"the Tait stiffness c0^2*rho0/gamma = {b:g} (c0 = {cfg.c0:g}, fluid.rho0 = "
                          f"{cfg.fluid.rho0:g}, fluid.gamma = {cfg.fluid.gamma:g}) must be positive and finite")
    m = cfg.fluid.rho0 * dx * dx
    if not 0 < m < math.inf:
        raise ConfigError(f"the particle mass fluid.rho0*dx^2 = {m:g} (fluid.rho0 = {cfg.fluid.rho0:g}, "
                          f"numerics.dx = {dx:g}) must be positive and finite")
    _check_scales(cfg)
    _check_time_step_limits(cfg)


def _check_scales(cfg: Config) -> None:
    """The kernels form h^4 (the Wendland gradient's 1/h^4) and rho^2 (the
    pressure terms p/rho^2): both must be normal double-precision numbers,
    or a division by zero (or an overflow) ends the run mid-step."""
    tiny = sys.float_info.min
    h, rho0 = cfg.h, cfg.fluid.rho0  # products, not **: a float power raises on overflow
    both = f"numerics.dx = {cfg.numerics.dx:g} and fluid.rho0 = {rho0:g}"
    # the viscous terms divide by (r^2 + (0.1 h)^2) rho_a rho_b (rho_a + rho_b)
    # (fluid._pair_terms), r < 2h: from 0.02 h^2 rho0^3 up to 10 h^2 rho0^3
    for name, value, source in (("h^4", h * h * h * h, f"numerics.dx = {cfg.numerics.dx:g}"),
                                ("rho0^2", rho0 * rho0, f"fluid.rho0 = {rho0:g}"),
                                ("0.02 h^2 rho0^3", 0.02 * h * h * rho0 * rho0 * rho0, both),
                                ("10 h^2 rho0^3", 10.0 * h * h * rho0 * rho0 * rho0, both)):
        if not tiny < value < math.inf:
            verb = "give" if source is both else "gives"
            raise ConfigError(f"{source} {verb} {name} = {value:g}, not representable in double "
                              f"precision; give lengths in m and densities in kg/m3")


def _check_time_step_limits(cfg: Config) -> None:
    """Inputs that the blow-up guard would only report as a collapsed time
    step at step 1.  c0 below sqrt(g H), the speed of the surface flow
    itself (a dam break's front runs at up to 2 sqrt(g H)), makes the flow
    supersonic; WCSPH wants c0 >= 10 |v|max (Monaghan 1994).  The viscous
    limit cfl h^2/(2 nu) (integrate.time_step) below the guard's floor
    guard.dt_min_fraction cfl h/c0 would stop every run at once."""
    if cfg.fluid.c0 == 0 and cfg.fluid.gravity == 0:
        raise ConfigError("fluid.gravity = 0: the speed of sound fluid.c0_factor sqrt(g H) would be 0; "
                          "give fluid.c0 (about 10 times the fastest flow speed)")
    surface = math.sqrt(cfg.fluid.gravity * cfg.tank.water_depth)
    if cfg.c0 < surface:
        raise ConfigError(f"c0 = {cfg.c0:g} m/s (fluid.c0, fluid.c0_factor) is below sqrt(g H) = "
                          f"{surface:g} m/s, the speed of the free-surface flow itself; weakly "
                          f"compressible SPH needs about 10 sqrt(g H)")
    nu, floor = cfg.fluid.nu, cfg.guard.dt_min_fraction * cfg.h / cfg.c0
    viscous = VISCOUS_DT_FACTOR * cfg.h * cfg.h / nu if nu > 0 else math.inf
    if viscous < floor:
        raise ConfigError(f"fluid.nu = {nu:g} m2/s: the viscous time-step limit cfl h^2/(2 nu) is below "
                          f"the guard's floor guard.dt_min_fraction cfl h/c0 (h^2/(2 nu) = {viscous:.3g} s, "
                          f"guard.dt_min_fraction h/c0 = {floor:.3g} s)")
    _check_step_count(cfg)
    _check_start_in_guard_band(cfg)


def _check_start_in_guard_band(cfg: Config) -> None:
    """The hydrostatic start is rho0 (1 + rho0 g H / B)^(1/gamma) at the
    bottom (Tait, B = c0^2 rho0 / gamma): a c0 just above sqrt(g H), or a
    tight guard.density_max, puts it above the guard band, and the guard
    stopped the run at step 1 ("the fluid density rose", which it had not)."""
    f, g = cfg.fluid, cfg.guard
    bottom = (1.0 + f.rho0 * f.gravity * cfg.tank.water_depth / cfg.tait_b) ** (1.0 / f.gamma)
    if bottom > g.density_max:
        raise ConfigError(f"the still water's density at the bottom, {bottom:.6g} rho0 (Tait with "
                          f"c0 = {cfg.c0:g} m/s: fluid.c0, fluid.c0_factor), lies above "
                          f"guard.density_max = {g.density_max:g}: raise c0 or guard.density_max")


def _check_step_count(cfg: Config) -> None:
    """Every step is at most dt = cfl min(h/c0, h^2/(2 nu)) (integrate.time_step),
    so reaching run.end_time takes at least end_time/dt steps; beyond
    MAX_STEPS the run could never end (say c0 = 1e30 m/s, or a cfl of 1e-300)."""
    h, nu = cfg.h, cfg.fluid.nu
    dt = cfg.numerics.cfl * min(h / cfg.c0, VISCOUS_DT_FACTOR * h * h / nu if nu > 0 else math.inf)
    steps = cfg.run.end_time / dt
    if not steps <= MAX_STEPS:
        raise ConfigError(f"run.end_time = {cfg.run.end_time:g} s takes at least {steps:.3g} time steps of at most "
                          f"cfl min(h/c0, h^2/(2 nu)) = {dt:.3g} s (numerics.cfl = {cfg.numerics.cfl:g}; c0 = "
                          f"{cfg.c0:g} m/s, from fluid.c0 or fluid.c0_factor; fluid.nu = {nu:g} m2/s); at most {MAX_STEPS:.0e} steps are allowed")


def _check_paei_element(cfg: Config) -> None:
    """On the starting lattice a particle's nearest neighbours are dx away:
    a PAEI element of half-width a = paei_half_width h < dx holds the
    particle alone, and its corrected density is its own (no correction)."""
    d = cfg.density
    if d.correction == "paei" and d.paei_half_width * cfg.numerics.h_factor < 1.0:
        raise ConfigError(f"density.paei_half_width = {d.paei_half_width:g}: the element's half-width "
                          f"{d.paei_half_width:g} h = {d.paei_half_width * cfg.numerics.h_factor:g} dx "
                          f"(numerics.h_factor = {cfg.numerics.h_factor:g}) must reach the nearest neighbours, "
                          f"dx away: at least 1/h_factor = {1.0 / cfg.numerics.h_factor:.4g}")


def _check_wall_layers(n: NumericsConfig) -> None:
    """Walls thinner than the kernel support 2h leave the fluid particles
    near them with a truncated kernel sum (Adami et al. 2012, sec. 2.3: the
    dummy layers fill the support), so they are refused."""
    needed = support_layers(n.h_factor)
    if 0 < n.wall_layers < needed:
        raise ConfigError(f"numerics.wall_layers = {n.wall_layers}: the walls must cover the kernel "
                          f"support 2h = {2.0 * n.h_factor:g} dx (numerics.h_factor = {n.h_factor:g}), "
                          f"at least {needed} layers; 0 = just enough")


def wall_layer_count(n: NumericsConfig) -> int:
    """numerics.wall_layers, or for 0 just enough layers to cover the kernel support."""
    return n.wall_layers or support_layers(n.h_factor)


def max_particles(cfg: Config) -> float:
    """An upper bound of the particle count of a tank case (psph.cases.geometry):
    the lattice sites of the tank interior (water, bodies) and of its wall
    layers (by default enough to cover the kernel support 2h)."""
    t, n = cfg.tank, cfg.numerics
    layers = wall_layer_count(n)
    return (t.width / n.dx + 2 * layers) * (t.height / n.dx + layers)


def merge(base: dict, extra: Mapping[str, Any]) -> dict:
    """Deep-merge two nested dicts (``extra`` wins); the inputs are not changed."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    for k, v in extra.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


def check_names(raw: Mapping[str, Any]) -> None:
    """Check the section and key names of one layer of values (a case file,
    say) on its own: an unknown name is an error no later layer can mend.
    Values are left to build_config, which sees every layer: a later one
    (``--set``, ``--dx``) may replace a bad value of an earlier one."""
    sections = {name: values for name, values in raw.items() if name != "case"}
    _check_section_names(sections)
    for name, values in sections.items():
        if isinstance(values, Mapping):  # not a table: a later layer may still give one
            fields = {f.name for f in dataclasses.fields(SECTIONS[name])}
            for key in values:
                if key not in fields:
                    raise _unknown_key(name, key, fields)


def _unknown_key(section: str, key: Any, fields: Iterable[str]) -> ConfigError:
    return ConfigError(f"unknown key {section}.{_name(key)}; allowed keys of [{section}]: "
                       f"{', '.join(sorted(fields))}")


def _check_section_names(raw: Mapping[str, Any]) -> None:
    for name in raw:
        if name not in SECTIONS:
            raise ConfigError(f"unknown section [{_name(name)}]; allowed sections: {', '.join(SECTIONS)}")


def build_config(raw: Mapping[str, Any], known_cases: tuple[str, ...]) -> Config:
    """Validate a nested dict of values into a :class:`Config`."""
    if not isinstance(raw, Mapping):
        raise ConfigError(f"the configuration must be a table, got {show(raw)}")
    raw = dict(raw)
    case = raw.pop("case", None)
    if not isinstance(case, str) or case not in known_cases:
        raise ConfigError(f"case = {show(case)}: allowed values are {', '.join(map(repr, known_cases))}")
    _check_section_names(raw)
    sections = {name: _build_section(name, cls, raw.get(name, {})) for name, cls in SECTIONS.items()}
    cfg = Config(case=case, **sections)
    _check_consistency(cfg)
    return cfg
