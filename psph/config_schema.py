"""The configuration's schema: one frozen dataclass per TOML section, each
field carrying its default, its validation rule (gt, ge, le, choices) and a
one-line doc, and :class:`Config`, the complete configuration of a run.

The rules are applied by :func:`psph.config.build_config`, the only way a
configuration is made from user input; import the classes from
:mod:`psph.config`, which re-exports them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any


def _spec(default: Any, *, gt: float | None = None, ge: float | None = None,
          le: float | None = None, choices: tuple[str, ...] | None = None,
          doc: str = "") -> Any:
    """A dataclass field carrying its validation rule and a one-line doc."""
    return field(default=default, metadata={"gt": gt, "ge": ge, "le": le,
                                            "choices": choices, "doc": doc})


@dataclass(frozen=True)
class TankConfig:
    """Tank and initial water geometry [m]; origin at the inner bottom-left corner."""

    width: float = _spec(1.0, gt=0, doc="inner tank width")
    height: float = _spec(1.5, gt=0, doc="inner tank (wall) height; the domain reaches twice this height")
    water_width: float = _spec(1.0, gt=0, doc="width of the initial water block, from the left wall")
    water_depth: float = _spec(1.0, gt=0, doc="depth of the initial water block")


@dataclass(frozen=True)
class FluidConfig:
    """Fluid properties (SI units)."""

    rho0: float = _spec(1000.0, gt=0, doc="reference density [kg/m3]")
    gravity: float = _spec(9.81, ge=0, doc="gravitational acceleration, pointing to -y [m/s2]")
    gamma: float = _spec(7.0, ge=1, doc="Tait exponent")
    c0: float = _spec(0.0, ge=0, doc="numerical speed of sound [m/s]; 0 = c0_factor*sqrt(g*water_depth)")
    c0_factor: float = _spec(10.0, gt=0, doc="c0 = c0_factor*sqrt(g*H) when c0 = 0")
    alpha: float = _spec(0.02, ge=0, doc="artificial viscosity coefficient (Monaghan)")
    nu: float = _spec(1.0e-6, ge=0, doc="kinematic laminar viscosity [m2/s] (Morris et al. 1997)")


@dataclass(frozen=True)
class NumericsConfig:
    """Discretisation."""

    dx: float = _spec(0.02, gt=0, doc="initial particle spacing [m]")
    # h >= dx: below it the kernel gradient of a linear field on the starting
    # lattice, sum_j V_j x_ji dW/dx_i, misses its exact value 1 by 9% at
    # 0.9 dx and 24% at 0.8 dx (Wendland; 2.4% at dx, 0.3% at 1.5 dx)
    h_factor: float = _spec(1.5, ge=1.0, le=4.0, doc="smoothing length h = h_factor*dx")
    kernel: str = _spec("wendland", choices=("wendland", "cubic"), doc="smoothing kernel")
    cfl: float = _spec(0.25, gt=0, le=1.0, doc="CFL number of the adaptive time step")
    pressure_form: str = _spec("monaghan", choices=("monaghan", "sum"),
                               doc="pressure gradient: p_i/rho_i^2+p_j/rho_j^2 (monaghan) or (p_i+p_j)/(rho_i rho_j) (sum)")
    wall_layers: int = _spec(0, ge=0, doc="layers of wall dummy particles, at least 2h/dx; 0 = just enough to cover the kernel support")
    wall_tension: bool = _spec(False, doc="let wall/body dummy particles take a negative extrapolated "
                                          "pressure (Adami et al. 2012 as published); false clips it at 0")
    wall_velocity: str = _spec("rigid", choices=("rigid", "noslip", "freeslip"),
                               doc="velocity of wall/body dummy particles in the viscous terms: their own "
                                   "(rigid), or extrapolated from the fluid, no-slip or free-slip (Adami et al. 2012)")


@dataclass(frozen=True)
class RunConfig:
    """When the run stops (absolute: time and steps since the run's start)."""

    end_time: float = _spec(1.0, gt=0, doc="simulated end time [s]")
    max_steps: int = _spec(0, ge=0, doc="stop after this many steps; 0 = no limit")

    @property
    def time_tolerance(self) -> float:
        """How near end_time counts as there: t is a sum of many steps, so
        the last one may fall short of end_time by round-off."""
        return 1e-12 * max(1.0, self.end_time)

    def reached(self, step: int, t: float) -> bool:
        """Whether a run at ``step`` and time ``t`` has no step left to take."""
        return (t >= self.end_time - self.time_tolerance
                or (self.max_steps > 0 and step >= self.max_steps))


@dataclass(frozen=True)
class DensityConfig:
    """Density correction (DESIGN section 4)."""

    correction: str = _spec("paei", choices=("none", "paei", "shepard", "delta"),
                            doc="density correction method")
    every: int = _spec(10, ge=1, doc="steps between corrections (paei, shepard)")
    # at most the kernel support 2h (DESIGN's suggestion; the still tank is
    # already unstable there, README): wider elements would widen the cells
    # and the halo beyond the kernel's and average over ever more of the tank
    paei_half_width: float = _spec(1.0, gt=0, le=2.0, doc="PAEI element half-width in units of h")
    paei_boundary: bool = _spec(True, doc="whether wall/body particles take part in PAEI")
    paei_fit: str = _spec("average", choices=("average", "linear"),
                          doc="PAEI value: the seed's element average, or psph's linear fit at the particle")
    delta: float = _spec(0.1, ge=0, doc="delta-SPH diffusion coefficient (Molteni & Colagrossi 2009)")


@dataclass(frozen=True)
class OutputConfig:
    """What is written and when."""

    interval: float = _spec(0.05, gt=0, doc="simulated seconds between frames")
    checkpoint_every: int = _spec(0, ge=0, doc="steps between checkpoints; 0 = none")
    checkpoint_seconds: float = _spec(0.0, ge=0, doc="wall-clock seconds between checkpoints; 0 = none")
    checkpoint_keep: int = _spec(3, ge=1, le=1000, doc="how many of the newest checkpoints to keep")
    diagnostics_every: int = _spec(10, ge=1, doc="steps between diagnostics records")


@dataclass(frozen=True)
class ParallelConfig:
    """Domain decomposition."""

    rebalance_threshold: float = _spec(0.1, gt=0, doc="rebalance the strips when the load imbalance exceeds this fraction")
    # a wall/body particle only pairs with fluid ones (measured: 0.64 of a
    # fluid particle's cost); 10 times a fluid particle is far beyond any cost
    boundary_weight: float = _spec(0.8, ge=0, le=10.0, doc="cost of a wall/body particle relative to a fluid particle (measured by python -m psph.bench_boundary, see README)")


@dataclass(frozen=True)
class GuardConfig:
    """Blow-up guard: the run stops on every rank, naming the cause, when a
    field is not finite, a particle leaves the domain box, or one of these
    bounds is crossed (checked every step)."""

    density_min: float = _spec(0.7, gt=0, le=1.0, doc="lowest allowed fluid density, in units of rho0")
    density_max: float = _spec(1.3, ge=1.0, doc="highest allowed fluid density, in units of rho0")
    # dt = cfl h/(c0 + |v|) drops below cfl h/c0 as soon as anything moves: a
    # fraction of 1 would stop every run; 0.5 is the floor at |v| = c0
    dt_min_fraction: float = _spec(0.01, ge=0, le=0.5, doc="lowest allowed dt, as a fraction of the acoustic step cfl*h/c0")
    keep_last_good: bool = _spec(True, doc="keep the previous step's state (by reference) to write on a blow-up")


@dataclass(frozen=True)
class BodyConfig:
    """A rectangular floating body (used by the floating_body case); lengths
    in m, per unit depth: mass in kg/m, inertia about the CG in kg m."""

    width: float = _spec(0.8, gt=0, doc="body width")
    height: float = _spec(0.4, gt=0, doc="body height")
    mass: float = _spec(160.0, gt=0, doc="mass per unit depth [kg/m] (0.16 rho0 L^2 for rho0 = 1000: half submerged)")
    inertia: float = _spec(10.72, gt=0, doc="moment of inertia about the CG [kg m] (0.01072 rho0 L^4)")
    cg_offset: float = _spec(0.08, doc="horizontal offset of the CG from the geometric centre [m]")
    x_centre: float = _spec(1.5, doc="initial x of the geometric centre [m]")
    y_centre: float = _spec(1.0, doc="initial y of the geometric centre [m] (1.0: on the waterline of water 1 m deep)")
    fixed: bool = _spec(False, doc="hold the body fixed (force measurement)")


@dataclass(frozen=True)
class GateConfig:
    """The gate that holds the dam_break column (used by that case only)."""

    speed: float = _spec(0.0, ge=0, doc="upward speed of the gate from t = 0 [m/s]; 0: no gate, "
                                        "the column is released at once")


SECTIONS: dict[str, type] = {
    "tank": TankConfig,
    "fluid": FluidConfig,
    "numerics": NumericsConfig,
    "run": RunConfig,
    "density": DensityConfig,
    "output": OutputConfig,
    "parallel": ParallelConfig,
    "guard": GuardConfig,
    "body": BodyConfig,
    "gate": GateConfig,
}


@dataclass(frozen=True)
class Config:
    """The complete, validated configuration of one run."""

    case: str
    tank: TankConfig
    fluid: FluidConfig
    numerics: NumericsConfig
    run: RunConfig
    density: DensityConfig
    output: OutputConfig
    parallel: ParallelConfig
    guard: GuardConfig
    body: BodyConfig
    gate: GateConfig

    @property
    def h(self) -> float:
        """Smoothing length [m]."""
        return self.numerics.h_factor * self.numerics.dx

    @property
    def c0(self) -> float:
        """Numerical speed of sound [m/s] (DESIGN section 3)."""
        if self.fluid.c0 > 0:
            return self.fluid.c0
        g = max(self.fluid.gravity, 1e-12)
        return self.fluid.c0_factor * math.sqrt(g * self.tank.water_depth)

    @property
    def tait_b(self) -> float:
        """Stiffness B = c0^2 rho0 / gamma of the Tait EOS [Pa] (DESIGN section 3)."""
        c0 = self.c0
        return c0 * c0 * self.fluid.rho0 / self.fluid.gamma
