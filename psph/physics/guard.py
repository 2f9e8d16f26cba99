"""Blow-up detection over the owned particles (one pass, no allocation).

A weakly compressible run is sound while every field is finite, every
particle stays inside the domain box and the fluid density stays near rho0
(the Tait EOS with c0 = 10 sqrt(gH) keeps |rho/rho0 - 1| near 1%, violent
impacts reach about 8%).  A free body must also stay off the tank's walls:
psph has no body-wall contact (body and wall particles do not interact;
only the fluid between them does), so a body whose surface reaches a wall
would pass into it.  :func:`first_unphysical` finds the first particle
that breaks one of these; the solver turns that into a BlowUpError raised on
every rank together (psph.solver.check_state).
"""
from __future__ import annotations

import math

from numba import njit

from psph.physics.fluid import BODY, FLUID

SOUND = 0
NOT_FINITE = 1
OUTSIDE_BOX = 2
DENSITY_LOW = 3
DENSITY_HIGH = 4
BODY_AT_WALL = 5

CAUSES = {NOT_FINITE: "a non-finite (NaN or inf) field", OUTSIDE_BOX: "a particle left the domain box",
          DENSITY_LOW: "the fluid density fell below the guard band",
          DENSITY_HIGH: "the fluid density rose above the guard band",
          BODY_AT_WALL: "a floating body reached a tank wall (psph has no body-wall contact)"}


@njit(cache=True)
def first_unphysical(x, y, vx, vy, rho, ax, ay, drho, kind, x0, x1, y0, y1, rho_lo, rho_hi,
                     body, free_body, wall_left, wall_right, wall_bottom, gap):
    """(index, cause) of the first owned particle that is not sound, or
    (-1, SOUND).  Non-finite fields come first: a NaN fails every
    comparison, so it would otherwise pass the box and density tests.

    A particle of a free body (``free_body[body[i]]``; a fixed one, such as
    the dam break's gate, moves as prescribed) closer than ``gap`` (half a
    spacing: its own extent) to a wall's inner face x = wall_left,
    x = wall_right or y = wall_bottom means the body's surface has reached
    the wall."""
    for i in range(x.size):
        if not (math.isfinite(x[i]) and math.isfinite(y[i]) and math.isfinite(vx[i])
                and math.isfinite(vy[i]) and math.isfinite(rho[i]) and math.isfinite(ax[i])
                and math.isfinite(ay[i]) and math.isfinite(drho[i])):
            return i, NOT_FINITE
        if not (x0 <= x[i] < x1 and y0 <= y[i] < y1):
            return i, OUTSIDE_BOX
        if kind[i] == FLUID:
            if rho[i] < rho_lo:
                return i, DENSITY_LOW
            if rho[i] > rho_hi:
                return i, DENSITY_HIGH
        elif kind[i] == BODY and free_body[body[i]]:
            if not (wall_left + gap <= x[i] <= wall_right - gap and y[i] >= wall_bottom + gap):
                return i, BODY_AT_WALL
    return -1, SOUND
