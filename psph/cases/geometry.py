"""Particle lattices for tanks and water blocks.

Coordinates: origin at the inner bottom-left corner of the tank, x to the
right, y up.  Fluid particles sit at cell centres ((i + 1/2) dx, (j + 1/2) dx);
wall dummy particles continue the same lattice outside the tank
(x < 0, x > W, y < 0), ``layers`` deep, so each wall surface lies half a
spacing from the first fluid particles (DESIGN section 3).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from psph.config import Config, wall_layer_count
from psph.particles import Particles
from psph.physics.fluid import BODY, FLUID, WALL


@dataclass(frozen=True)
class CaseSetup:
    """What a case builder returns: all particles (every rank builds the same
    set) and the box the lattice must cover."""

    particles: Particles
    box: tuple[float, float, float, float]  # xmin, xmax, ymin, ymax
    water_depth: float  # H of the hydrostatic initial state
    bodies: tuple = ()  # ((RigidBody, BodyState), ...) in body-index order


def wall_layers(cfg: Config) -> int:
    """Enough dummy layers to cover the kernel support (or the configured number)."""
    return wall_layer_count(cfg.numerics)


def _centres(lo: float, hi: float, dx: float) -> np.ndarray:
    n = int(round((hi - lo) / dx))
    return lo + (np.arange(n) + 0.5) * dx


def block(x0: float, x1: float, y0: float, y1: float, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centred lattice filling [x0, x1] x [y0, y1]."""
    xs, ys = np.meshgrid(_centres(x0, x1, dx), _centres(y0, y1, dx), indexing="ij")
    return xs.ravel(), ys.ravel()


def body_block(outline: tuple[float, float, float, float], cg: tuple[float, float],
               cfg: Config, first_gid: int, index: int = 0) -> Particles:
    """BODY particles of body ``index`` filling the block (x0, x1, y0, y1) on
    the fluid's lattice, with density rho0, mass rho0 dx^2, gids from
    ``first_gid`` and body-frame offsets (bx, by) from the centre of gravity ``cg``."""
    dx, rho0 = cfg.numerics.dx, cfg.fluid.rho0
    x, y = block(*outline, dx)
    n = x.size
    return Particles.from_arrays(x=x, y=y, rho=np.full(n, rho0), m=np.full(n, rho0 * dx * dx),
                                 kind=np.full(n, BODY, np.int8),
                                 gid=np.arange(first_gid, first_gid + n),
                                 body=np.full(n, index, np.int8), bx=x - cg[0], by=y - cg[1])


def tank_walls(width: float, height: float, dx: float, layers: int) -> tuple[np.ndarray, np.ndarray]:
    """Left, right and bottom walls (corners included) of an open tank."""
    t = layers * dx
    xl, yl = block(-t, 0.0, 0.0, height, dx)
    xr, yr = block(width, width + t, 0.0, height, dx)
    xb, yb = block(-t, width + t, -t, 0.0, dx)
    return np.concatenate([xl, xr, xb]), np.concatenate([yl, yr, yb])


def hydrostatic_density(y: np.ndarray, depth: float, cfg: Config) -> np.ndarray:
    """Density of the hydrostatic state, inverted from the Tait EOS:
    rho = rho0 (1 + rho0 g (H - y) / B)^(1/gamma).

    The power is libm's (math.pow, as in the kernels), element by element,
    not numpy's: numpy picks its float64 power by the CPU, and on one with
    AVX-512 runs SIMD code of its own whose last bits differ from libm's,
    so the start state, and every chaotic run from it, would depend on it."""
    f = cfg.fluid
    base = 1.0 + f.rho0 * f.gravity * (depth - y) / cfg.tait_b
    exponent = 1.0 / f.gamma
    return f.rho0 * np.fromiter((math.pow(b, exponent) for b in base), dtype=float, count=base.size)


def tank_with_water(cfg: Config, water_x: tuple[float, float], water_depth: float,
                    keep_fluid=None) -> CaseSetup:
    """A tank (cfg.tank) with a water block [x0, x1] x [0, depth] at rest in
    hydrostatic equilibrium.  Particle masses are rho dx^2 so that each
    particle's volume m/rho is dx^2 at the start; gids: fluid first, walls
    after.  ``keep_fluid(x, y)`` may remove fluid particles (a body's volume)."""
    dx = cfg.numerics.dx
    t = cfg.tank
    layers = wall_layers(cfg)
    fx, fy = block(water_x[0], water_x[1], 0.0, water_depth, dx)
    if keep_fluid is not None:  # e.g. no water inside a body
        keep = keep_fluid(fx, fy)
        fx, fy = fx[keep], fy[keep]
    wx, wy = tank_walls(t.width, t.height, dx, layers)
    rho_f = hydrostatic_density(fy, water_depth, cfg)
    n_f, n_w = fx.size, wx.size
    x = np.concatenate([fx, wx])
    y = np.concatenate([fy, wy])
    rho = np.concatenate([rho_f, np.full(n_w, cfg.fluid.rho0)])
    kind = np.concatenate([np.full(n_f, FLUID, np.int8), np.full(n_w, WALL, np.int8)])
    parts = Particles.from_arrays(x=x, y=y, rho=rho, m=rho * dx * dx, kind=kind,
                                  gid=np.arange(n_f + n_w, dtype=np.int64))
    return CaseSetup(parts, domain_box(cfg), water_depth)


def domain_box(cfg: Config) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the domain: the tank with its wall layers, up to
    twice the wall height.  Splashes and run-up jets may rise above the
    (open) walls and fall back; beyond that they are lost."""
    dx, t, layers = cfg.numerics.dx, cfg.tank, wall_layers(cfg)
    return (-layers * dx, t.width + layers * dx, -layers * dx, 2.0 * t.height)
