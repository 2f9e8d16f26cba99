"""Dam break: a water column a wide and 2a high (a = 0.146 m) at the left
wall of a tank 4a wide (Koshizuka & Oka 1996; Martin & Moyce 1952).
The column collapses at t = 0; the surge front X = x/a against
T = t sqrt(2 g / a) is compared with the experiment.

The tank's walls are 8a high (the water column is 2a): the jet that runs
up the far wall after the impact passes 4a from T = 4.6, and over walls 4a
high it rose to 5.9-6.8a (a/40, each density correction) and 7.0a (a/200)
by T = 6, some of it flying out of the tank (with Shepard's correction at
a/40), which ends a run.

By default the column is released at once.  With ``gate.speed`` > 0 a gate
holds it instead, as in the experiments: a plate as many particle layers
thick as the walls against the column's right face, from the bed to one plate
thickness above the water, lifted at that constant speed from t = 0.  It is
a body that the fluid does not move (RigidBody.fixed), so the run's /body
series hold the fluid's load on it.
"""
from __future__ import annotations

from psph.cases.geometry import CaseSetup, body_block, domain_box, tank_with_water, wall_layers
from psph.config import Config
from psph.errors import ConfigError
from psph.particles import Particles
from psph.physics.body import BodyState, RigidBody

A = 0.146
DESCRIPTION = "collapse of a water column a x 2a in a tank 4a wide (a = 0.146 m)"

DEFAULTS = {
    "tank": {"width": 4 * A, "height": 8 * A, "water_width": A, "water_depth": 2 * A},
    "numerics": {"dx": A / 40},
    "run": {"end_time": 0.52},  # T = t sqrt(2g/a) = 6
    "output": {"interval": 0.005},
}


def gate_outline(cfg: Config) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the gate at t = 0."""
    t = cfg.tank
    thickness = wall_layers(cfg) * cfg.numerics.dx
    return t.water_width, t.water_width + thickness, 0.0, t.water_depth + thickness


def check(cfg: Config) -> None:
    """The gate (if any) fits beside the column and stays inside the domain."""
    if cfg.gate.speed <= 0:
        return
    x0, x1, y0, y1 = gate_outline(cfg)
    top_at_end = y1 + cfg.gate.speed * cfg.run.end_time
    if x1 >= cfg.tank.width:
        raise ConfigError(f"tank.water_width = {cfg.tank.water_width:g}: no room for the gate "
                          f"({x1 - x0:g} m thick) between the water and the right wall")
    top = domain_box(cfg)[3]
    if top_at_end > top:
        raise ConfigError(f"gate.speed = {cfg.gate.speed:g} m/s lifts the gate's top to {top_at_end:g} m "
                          f"by run.end_time = {cfg.run.end_time:g} s, above the domain "
                          f"({top:g} m, twice tank.height)")


def _add_gate(cfg: Config, tank: CaseSetup) -> CaseSetup:
    x0, x1, y0, y1 = gate_outline(cfg)
    cg = (0.5 * (x0 + x1), 0.5 * (y0 + y1))
    gate = body_block((x0, x1, y0, y1), cg, cfg, tank.particles.n)
    # mass and inertia of the plate as if it were water: a fixed body never uses them
    mass = cfg.fluid.rho0 * (x1 - x0) * (y1 - y0)
    rigid = RigidBody(mass=mass, inertia=mass * ((x1 - x0) ** 2 + (y1 - y0) ** 2) / 12.0, fixed=True)
    state = BodyState(x=cg[0], y=cg[1], theta=0.0, vy=cfg.gate.speed)
    return CaseSetup(Particles.concat([tank.particles, gate]), tank.box, tank.water_depth,
                     bodies=((rigid, state),))


def build(cfg: Config) -> CaseSetup:
    check(cfg)
    tank = tank_with_water(cfg, (0.0, cfg.tank.water_width), cfg.tank.water_depth)
    return _add_gate(cfg, tank) if cfg.gate.speed > 0 else tank
