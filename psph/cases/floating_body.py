"""The seed paper's floating body (Seo et al. 2021, Figs. 2-3): a box
0.8 L x 0.4 L (L = 1 m), mass 0.16 rho0 L^2 (half submerged), inertia
0.01072 rho0 L^4 about its CG, the CG shifted horizontally by e = 0.08 L
from the geometric centre, released upright in a tank 3 L wide with water
1 L deep.  It heels to the exact equilibrium of psph.exact."""
from __future__ import annotations

from psph.cases.geometry import CaseSetup, body_block, tank_with_water
from psph.config import Config, is_whole_spacings
from psph.errors import ConfigError
from psph.particles import Particles
from psph.physics.body import BodyState, RigidBody

DESCRIPTION = "box 0.8 x 0.4 m with an off-centre CG heeling to its floating equilibrium"

DEFAULTS = {
    "tank": {"width": 3.0, "height": 2.0, "water_width": 3.0, "water_depth": 1.0},
    # A tank of still water has almost no physical dissipation at this scale: with
    # alpha = 0.02 the sloshing keeps the body rolling by +-2 degrees after
    # 10 s; alpha = 0.1 damps it to +-0.5 degree at 10 s and 0.1 degree at
    # 20 s (the static equilibrium itself does not depend on viscosity).
    # Measured, see README.
    "fluid": {"alpha": 0.1},
    "numerics": {"dx": 0.025},
    "run": {"end_time": 20.0},  # the slow roll of the tank has decayed by then
    "output": {"interval": 0.05},
}


def body_outline(cfg: Config) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the body at the start."""
    b = cfg.body
    return (b.x_centre - 0.5 * b.width, b.x_centre + 0.5 * b.width,
            b.y_centre - 0.5 * b.height, b.y_centre + 0.5 * b.height)


def check(cfg: Config) -> None:
    """The body lies inside the tank, is resolved, and its CG lies within it."""
    x0, x1, y0, y1 = body_outline(cfg)
    t = cfg.tank
    if x0 <= 0 or x1 >= t.width or y0 <= 0 or y1 >= t.height:
        raise ConfigError(f"the body [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] m must lie strictly inside the tank "
                          f"(0, {t.width:g}) x (0, {t.height:g}) m, clear of its walls (psph has no "
                          f"body-wall contact) and below their top (body.x_centre, body.y_centre, "
                          f"body.width, body.height)")
    if min(cfg.body.width, cfg.body.height) < 4 * cfg.numerics.dx:
        raise ConfigError(f"numerics.dx = {cfg.numerics.dx}: the body must be at least 4 particles across")
    for key in ("width", "height"):
        # the particles fill the outline that psph.exact's equilibrium takes, and
        # lie dx/2 inside it, so an outline inside the tank keeps them off the
        # walls (the guard stops a free body within dx/2 of one)
        length, dx = getattr(cfg.body, key), cfg.numerics.dx
        if not is_whole_spacings(length, dx):
            raise ConfigError(f"body.{key} = {length:g} is {length / dx:.4f} spacings of numerics.dx = "
                              f"{dx:g}: the body must be a whole number of particles across")
    if abs(cfg.body.cg_offset) >= 0.5 * cfg.body.width:
        raise ConfigError(f"body.cg_offset = {cfg.body.cg_offset}: must lie within the body's half-width")


def build(cfg: Config) -> CaseSetup:
    check(cfg)
    x0, x1, y0, y1 = body_outline(cfg)

    def outside_body(x, y):
        return ~((x > x0) & (x < x1) & (y > y0) & (y < y1))

    tank = tank_with_water(cfg, (0.0, cfg.tank.water_width), cfg.tank.water_depth, outside_body)
    cg = (cfg.body.x_centre + cfg.body.cg_offset, cfg.body.y_centre)
    body = body_block((x0, x1, y0, y1), cg, cfg, tank.particles.n)
    rigid = RigidBody(mass=cfg.body.mass, inertia=cfg.body.inertia, fixed=cfg.body.fixed)
    state = BodyState(x=cg[0], y=cg[1], theta=0.0)
    return CaseSetup(Particles.concat([tank.particles, body]), tank.box, tank.water_depth,
                     bodies=((rigid, state),))
