"""Kick-drift-kick (velocity Verlet) time integration with one force
evaluation per step.

With the rates (a^n, Drho^n) of the previous evaluation:
    v^{n+1/2}   = v^n + dt/2 a^n,     rho^{n+1/2} = rho^n + dt/2 Drho^n
    x^{n+1}     = x^n + dt v^{n+1/2}
    (a^{n+1}, Drho^{n+1}) = F(x^{n+1}, v*, rho*)   with the predictions
    v* = v^{n+1/2} + dt/2 a^n,        rho* = rho^{n+1/2} + dt/2 Drho^n
    v^{n+1}     = v^{n+1/2} + dt/2 a^{n+1},   rho^{n+1} = rho^{n+1/2} + dt/2 Drho^{n+1}
Positions are second order (velocity Verlet); the velocity-dependent terms
see an O(dt^2) prediction error, which enters v^{n+1} at O(dt^3), so the
scheme stays globally second order (cf. the Verlet scheme of
DualSPHysics, Crespo et al. 2015, and Monaghan 2005 sec. 7).  The density
is kicked like the velocity, so for the acoustic (pressure-velocity)
coupling the scheme is not symplectic: on dv/dt = -w q, dq/dt = w v it
amplifies by about 1 + (w dt)^4/4 per step, which the artificial viscosity
and the density corrections outweigh (README, Density correction).
Between the drift and the second kick the owned arrays hold the half-step
values (they migrate with the particle); the predictions live only in the
per-step neighbour view.  Only fluid particles are moved here; walls are
fixed and bodies move rigidly.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from psph.physics.fluid import FLUID
from psph.physics.support import VISCOUS_DT_FACTOR


@njit(cache=True)
def half_kick(vx, vy, rho, ax, ay, drho, kind, dt):
    """v += dt/2 a, rho += dt/2 Drho for the fluid.  Returns max |v|^2."""
    half = 0.5 * dt
    vmax2 = 0.0
    for k in range(vx.size):
        if kind[k] != FLUID:
            continue
        vx[k] += half * ax[k]
        vy[k] += half * ay[k]
        rho[k] += half * drho[k]
        v2 = vx[k] * vx[k] + vy[k] * vy[k]
        if v2 > vmax2:
            vmax2 = v2
    return vmax2


@njit(cache=True)
def kick_drift(x, y, vx, vy, rho, ax, ay, drho, kind, dt):
    """The first half of a step in one pass, into new arrays (the inputs are
    left as they were: they are the previous step's state, kept for a
    blow-up dump by reference, restart.LastGood):
        v^{n+1/2} = v^n + dt/2 a^n,  rho^{n+1/2} = rho^n + dt/2 Drho^n,
        x^{n+1} = x^n + dt v^{n+1/2}
    for the fluid; the other particles keep their values.  Returns
    (x, y, vx, vy, rho) after the step."""
    half = 0.5 * dt
    n = x.size
    x1, y1, vx1, vy1, rho1 = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):  # each output written once (no copy first: that measured 2x slower)
        vxk, vyk, rhok = vx[k], vy[k], rho[k]
        if kind[k] == FLUID:
            vxk += half * ax[k]
            vyk += half * ay[k]
            rhok += half * drho[k]
            x1[k] = x[k] + dt * vxk
            y1[k] = y[k] + dt * vyk
        else:
            x1[k] = x[k]
            y1[k] = y[k]
        vx1[k] = vxk
        vy1[k] = vyk
        rho1[k] = rhok
    return x1, y1, vx1, vy1, rho1


@njit(cache=True)
def predict(vx, vy, rho, ax, ay, drho, kind, dt):
    """The predictions v* = v^{n+1/2} + dt/2 a^n, rho* likewise (new arrays);
    non-fluid particles keep their own values."""
    half = 0.5 * dt
    pvx = vx.copy()
    pvy = vy.copy()
    prho = rho.copy()
    for k in range(vx.size):
        if kind[k] == FLUID:
            pvx[k] += half * ax[k]
            pvy[k] += half * ay[k]
            prho[k] += half * drho[k]
    return pvx, pvy, prho


@njit(cache=True)
def max_speed2(vx, vy, kind):
    """max |v|^2 over the fluid particles (0 if none)."""
    vmax2 = 0.0
    for k in range(vx.size):
        if kind[k] == FLUID:
            v2 = vx[k] * vx[k] + vy[k] * vy[k]
            if v2 > vmax2:
                vmax2 = v2
    return vmax2


def time_step(cfl: float, h: float, c0: float, vmax: float, amax: float, nu: float) -> float:
    """dt = CFL min(h/(c0 + |v|max), sqrt(h/|a|max), h^2/(2 nu)) (DESIGN
    section 3; Monaghan 1992, and Morris et al. 1997 for the viscous limit:
    0.125 h^2/nu at CFL = 0.25; VISCOUS_DT_FACTOR)."""
    dt = h / (c0 + vmax)
    if amax > 0.0:
        dt = min(dt, float(np.sqrt(h / amax)))
    if nu > 0.0:
        dt = min(dt, VISCOUS_DT_FACTOR * h * h / nu)
    return cfl * dt
