"""The time loop: wires the physics kernels, the strip domain and the output.

A serial run is the one-rank case of the parallel one: the same domain
object (with no neighbours), the same halo calls (to MPI.PROC_NULL), the same
collective writes.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from psph.config import Config
from psph.errors import BlowUpError
from psph.parallel.domain import StripDomain
from psph.particles import NeighbourView, Particles
from psph.physics.body import (BodyState, RigidBody, body_particle_forces, place_body_particles,
                               rigid_accelerations)
from psph.physics.boundary import copy_boundary_values, extrapolate_boundary
from psph.physics.density import REINITIALISING, paei_density, shepard_density
from psph.physics.fluid import (BODY, FLUID, PRESSURE_FORMS, WALL_NOSLIP, WALL_RIGID,
                               WALL_VELOCITIES, eos_pressure, fluid_rates)
from psph.physics.guard import CAUSES, DENSITY_HIGH, DENSITY_LOW, first_unphysical
from psph.physics.integrate import half_kick, kick_drift, max_speed2, predict, time_step
from psph.physics.kernels import KERNEL_IDS


@dataclass(frozen=True)
class SolverParams:
    """Numbers the kernels need, derived once from the configuration."""

    h: float
    kernel: int
    c0: float
    rho0: float
    b: float
    gamma: float
    alpha: float
    nu: float
    gx: float
    gy: float
    cfl: float
    pressure_form: int
    correction: str = "none"
    correction_every: int = 1
    paei_half_width: float = 0.0  # [m]
    paei_boundary: bool = False
    paei_linear: bool = False  # density.paei_fit == "linear"
    wall_tension: bool = False  # boundary.extrapolate_boundary: negative wall pressures kept
    wall_velocity: int = WALL_RIGID  # fluid.WALL_VELOCITIES: boundary velocity in the viscous terms
    delta: float = 0.0  # delta-SPH coefficient, 0 unless correction == "delta"
    bodies: tuple[RigidBody, ...] = ()
    # blow-up guard (psph.physics.guard): fluid density band [kg/m3], dt floor [s],
    # domain box (x0, x1, y0, y1) [m]
    rho_band: tuple[float, float] = (0.0, math.inf)
    dt_floor: float = 0.0
    box: tuple[float, float, float, float] = (-math.inf, math.inf, -math.inf, math.inf)
    # the tank walls' inner faces (x left, x right, y bottom) [m] and half a spacing:
    # a free body's particle nearer a face than that has reached the wall
    walls: tuple[float, float, float] = (-math.inf, math.inf, -math.inf)
    half_dx: float = 0.0

    @classmethod
    def from_config(cls, cfg: Config, bodies: tuple[RigidBody, ...] = (),
                    box: tuple[float, float, float, float] | None = None) -> "SolverParams":
        f, g = cfg.fluid, cfg.guard
        c0 = cfg.c0
        return cls(h=cfg.h, kernel=KERNEL_IDS[cfg.numerics.kernel], c0=c0, rho0=f.rho0,
                   b=cfg.tait_b, gamma=f.gamma, alpha=f.alpha, nu=f.nu,
                   gx=0.0, gy=-f.gravity, cfl=cfg.numerics.cfl,
                   pressure_form=PRESSURE_FORMS[cfg.numerics.pressure_form],
                   correction=cfg.density.correction, correction_every=cfg.density.every,
                   paei_half_width=cfg.density.paei_half_width * cfg.h,
                   paei_boundary=cfg.density.paei_boundary,
                   paei_linear=cfg.density.paei_fit == "linear",
                   wall_tension=cfg.numerics.wall_tension,
                   wall_velocity=WALL_VELOCITIES[cfg.numerics.wall_velocity],
                   delta=cfg.density.delta if cfg.density.correction == "delta" else 0.0,
                   bodies=bodies, rho_band=(g.density_min * f.rho0, g.density_max * f.rho0),
                   dt_floor=g.dt_min_fraction * cfg.numerics.cfl * cfg.h / c0,
                   box=box if box is not None else cls.box,
                   walls=(0.0, cfg.tank.width, 0.0), half_dx=0.5 * cfg.numerics.dx)


@dataclass
class RunState:
    """Everything that evolves: the owned particles, time, step, next dt."""

    owned: Particles
    t: float = 0.0
    step: int = 0
    dt: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)
    bodies: list[BodyState] = field(default_factory=list)


def compute_rates(dom: StripDomain, owned: Particles, dt: float, prm: SolverParams,
                  bodies: list[BodyState] | None = None) -> float:
    """One force evaluation at the current positions with the predicted
    velocities and densities (integrate.py).  Fills owned.ax, ay, drho (and
    the boundary particles' p, rho) and the bodies' fluid force and torque;
    returns the local max |a|."""
    pvx, pvy, prho = predict(owned.vx, owned.vy, owned.rho, owned.ax, owned.ay, owned.drho,
                             owned.kind, dt)
    view = dom.build_view(owned, pvx, pvy, prho)
    eos_pressure(view.rho, view.kind, prm.rho0, prm.b, prm.gamma, view.p)
    awx, awy = np.zeros(owned.n), np.zeros(owned.n)
    for b, (rigid, state) in enumerate(zip(prm.bodies, bodies or [])):
        rigid_accelerations(owned.x, owned.y, owned.body == b, state,
                            state.acceleration(rigid, prm.gy), awx, awy)
    # the velocities the viscous terms read (boundary.py's docstring): for
    # no-slip walls a copy of the view's with the boundary particles' eq. 23
    # values, the ghosts' taken from their owners like p and rho so that they
    # do not depend on where the cuts lie; otherwise the view's own
    no_slip = prm.wall_velocity == WALL_NOSLIP
    wvx, wvy = (view.vx.copy(), view.vy.copy()) if no_slip else (view.vx, view.vy)
    extrapolate_boundary(view.x, view.y, view.rho, view.p, view.kind, view.cell,
                         view.cell_start, view.ny, view.ncols, view.o0, view.o1,
                         prm.h, prm.kernel, prm.gx, prm.gy, awx, awy,
                         prm.rho0, prm.b, prm.gamma, prm.wall_tension,
                         view.vx, view.vy, no_slip, wvx, wvy)
    dom.refresh(view, (view.p, view.rho, wvx, wvy) if no_slip else (view.p, view.rho))
    amax2 = fluid_rates(view.x, view.y, view.vx, view.vy, view.rho, view.p, view.m, view.kind,
                        view.cell, view.cell_start, view.ny, view.ncols, view.o0, view.o1,
                        prm.h, prm.kernel, prm.c0, prm.alpha, prm.nu, prm.gx, prm.gy,
                        prm.pressure_form, prm.delta, prm.wall_velocity, wvx, wvy,
                        owned.ax, owned.ay, owned.drho)
    # boundary particles keep their extrapolated p and rho (for the output)
    copy_boundary_values(owned.kind, view.p, view.rho, view.o0, owned.p, owned.rho)
    if prm.bodies:
        reduce_body_loads(dom, owned, view, prm, bodies or [], wvx, wvy)
    return math.sqrt(amax2)


def reduce_body_loads(dom: StripDomain, owned: Particles, view: NeighbourView,
                      prm: SolverParams, bodies: list[BodyState],
                      wvx: np.ndarray, wvy: np.ndarray) -> None:
    """Fluid force and torque on every body, summed exactly over all body
    particles of all ranks (math.fsum: the same on every rank, any rank count)."""
    fx, fy = np.zeros(owned.n), np.zeros(owned.n)
    body_particle_forces(view.x, view.y, view.vx, view.vy, view.rho, view.p, view.m, view.kind,
                         view.cell, view.cell_start, view.ny, view.ncols, view.o0, view.o1,
                         prm.h, prm.kernel, prm.c0, prm.alpha, prm.nu, prm.pressure_form,
                         prm.wall_velocity, wvx, wvy, fx, fy)
    on_body = np.flatnonzero(owned.kind == BODY)
    which = owned.body[on_body]
    terms = np.zeros((on_body.size, 3 * len(bodies)))  # (fx, fy, torque) per body
    for b, state in enumerate(bodies):
        sel = which == b
        k = on_body[sel]
        rx, ry = owned.x[k] - state.x, owned.y[k] - state.y
        terms[sel, 3 * b] = fx[k]
        terms[sel, 3 * b + 1] = fy[k]
        terms[sel, 3 * b + 2] = rx * fy[k] - ry * fx[k]
    sums = dom.comm.exact_sums(terms)
    for b, state in enumerate(bodies):
        state.fx, state.fy, state.torque = (float(v) for v in sums[3 * b:3 * b + 3])


def move_bodies(owned: Particles, prm: SolverParams, bodies: list[BodyState],
                predict_dt: float) -> None:
    """Put the body particles where their bodies are, with the rigid velocity
    V + omega x r (predicted by predict_dt/2 with the last loads, as the fluid's)."""
    for b, (rigid, state) in enumerate(zip(prm.bodies, bodies)):
        ax, ay, al = state.acceleration(rigid, prm.gy)
        half = 0.5 * predict_dt
        vel = (state.vx + half * ax, state.vy + half * ay, state.omega + half * al)
        # the body's state is the same on every rank (its load is an exact
        # global sum), so every rank raises here alike
        if not all(math.isfinite(v) for v in (state.x, state.y, state.theta, *vel)):
            raise BlowUpError(f"body {b}: a non-finite state, x_G = ({state.x:.6g}, {state.y:.6g}) m, "
                              f"theta = {state.theta:.6g} rad, velocity ({vel[0]:.4g}, {vel[1]:.4g}) m/s, "
                              f"omega = {vel[2]:.4g} rad/s, from the fluid load F = ({state.fx:.4g}, "
                              f"{state.fy:.4g}) N/m, T = {state.torque:.4g} N "
                              f"(body.mass = {rigid.mass:g}, body.inertia = {rigid.inertia:g})")
        place_body_particles(owned.x, owned.y, owned.vx, owned.vy, owned.bx, owned.by,
                             owned.body == b, state, vel)


def correct_density(dom: StripDomain, owned: Particles, prm: SolverParams) -> None:
    """Re-initialise the fluid density (PAEI or Shepard) from the current
    state; ghosts are exchanged afresh since the densities just changed."""
    view = dom.build_view(owned, owned.vx, owned.vy, owned.rho)
    out = np.empty(owned.n)
    if prm.correction == "paei":
        paei_density(view.x, view.y, view.rho, view.m, view.kind, view.cell, view.cell_start,
                     view.ny, view.ncols, view.x0, view.y0, view.cs, view.o0, view.o1,
                     prm.paei_half_width, prm.paei_boundary, prm.paei_linear, out)
    else:
        shepard_density(view.x, view.y, view.rho, view.m, view.kind, view.cell, view.cell_start,
                        view.ny, view.ncols, view.o0, view.o1, prm.h, prm.kernel, out)
    fluid = owned.kind == FLUID
    owned.rho[fluid] = out[fluid]


def next_dt(dom: StripDomain, owned: Particles, amax: float, prm: SolverParams) -> float:
    """The global adaptive time step; a non-finite rate or a step below the
    floor prm.dt_floor is a blow-up on every rank (the reduced values agree)."""
    vmax = math.sqrt(max_speed2(owned.vx, owned.vy, owned.kind))
    gmax = dom.comm.max(np.array([amax, vmax]))
    if not np.all(np.isfinite(gmax)):
        raise BlowUpError("non-finite acceleration or velocity (the time step collapsed)")
    dt = time_step(prm.cfl, prm.h, prm.c0, float(gmax[1]), float(gmax[0]), prm.nu)
    if dt < prm.dt_floor:  # the same on every rank: name the particles that set it
        fastest = dom.comm.allgather(_extreme_particle(owned, owned.vx, owned.vy))
        pushed = dom.comm.allgather(_extreme_particle(owned, owned.ax, owned.ay))
        raise BlowUpError(f"the time step collapsed: dt = {dt:.3e} s is below the floor "
                          f"{prm.dt_floor:.3e} s (guard.dt_min_fraction); fastest: {max(fastest)[1]}; "
                          f"largest acceleration: {max(pushed)[1]}")
    return dt


def _extreme_particle(o: Particles, ux: np.ndarray, uy: np.ndarray) -> tuple[float, str]:
    """(|u|, description) of this rank's fluid particle with the largest |u|."""
    fluid = np.nonzero(o.kind == FLUID)[0]
    if fluid.size == 0:
        return (-1.0, "none")
    mag = np.hypot(ux[fluid], uy[fluid])
    k = fluid[int(np.argmax(mag))]
    return (float(mag.max()), f"particle gid {o.gid[k]} at x = {o.x[k]:.6g}, y = {o.y[k]:.6g} m "
                              f"(|v| = {math.hypot(o.vx[k], o.vy[k]):.3e} m/s, "
                              f"|a| = {math.hypot(o.ax[k], o.ay[k]):.3e} m/s2)")


def check_state(dom: StripDomain, owned: Particles, prm: SolverParams) -> None:
    """The blow-up guard (psph.physics.guard) over all ranks: if any rank
    holds an unsound particle, every rank raises the same BlowUpError naming
    the cause, the particle's gid and its position (the lowest failing rank's)."""
    o = owned
    free = np.array([not rigid.fixed for rigid in prm.bodies] or [False])
    i, cause = first_unphysical(o.x, o.y, o.vx, o.vy, o.rho, o.ax, o.ay, o.drho, o.kind,
                                *prm.box, *prm.rho_band, o.body, free, *prm.walls, prm.half_dx)
    problem = None
    if i >= 0:
        band = (f" (guard band {prm.rho_band[0]:.6g} to {prm.rho_band[1]:.6g})"
                if cause in (DENSITY_LOW, DENSITY_HIGH) else "")
        which = f"body {o.body[i]}" if o.kind[i] == BODY else f"kind {o.kind[i]}"
        problem = (f"{CAUSES[cause]}: particle gid {o.gid[i]} ({which}) at "
                   f"x = {o.x[i]:.6g}, y = {o.y[i]:.6g} m, v = ({o.vx[i]:.4g}, {o.vy[i]:.4g}) m/s, "
                   f"rho = {o.rho[i]:.6g} kg/m3{band}")
    dom.raise_everywhere(("BlowUpError", problem) if problem else None)


def hold_bodies_at_rest(prm: SolverParams, bodies: list[BodyState]) -> None:
    """Before the first force evaluation there is no fluid load to lag, yet
    the body particles' pressure extrapolation reads the body's acceleration
    a_w (Adami et al. 2012, eq. 27, through g - a_w).  The bodies start at
    rest, so take the load that holds them there: their weight, no torque
    (a_w = 0).  A zero load meant free fall (a_w = g), which dropped the
    hydrostatic term from the extrapolation: 7% too much lift at t = 0 at
    L/40 (about 2.7 dx/L), a spurious kick at release."""
    for rigid, state in zip(prm.bodies, bodies):
        if not rigid.fixed:
            state.fx, state.fy, state.torque = 0.0, -rigid.mass * prm.gy, 0.0


def initialise(dom: StripDomain, everything: Particles, prm: SolverParams,
               bodies: list[BodyState] | None = None) -> RunState:
    """The run's start from the case's particles (all of them, on every
    rank): the bodies placed at their start, the particles distributed to
    their strips, and the rates (and body loads) at t = 0, the only extra
    force evaluation, and the first dt.

    The bodies are placed before the distribution: x_G + R(0) xi need not
    equal the builder's position to the last bit (x_G + (x - x_G) != x in
    floating point), and a particle it moves across a lattice column (seen:
    0.11999999999999997 -> 0.12) must be sorted, and owned, by where it is.
    Placed after, the first view used the distribution's cells: on 4 ranks
    a rank sent such particles as ghosts of the wrong column, and the run
    differed from the 1-rank one from t = 0."""
    bodies = list(bodies or [])
    hold_bodies_at_rest(prm, bodies)
    move_bodies(everything, prm, bodies, 0.0)
    owned = dom.distribute(everything)
    amax = compute_rates(dom, owned, 0.0, prm, bodies)
    return RunState(owned=owned, dt=next_dt(dom, owned, amax, prm), bodies=bodies)


def advance(state: RunState, dom: StripDomain, prm: SolverParams, dt: float) -> None:
    """One kick-drift-kick step of length dt (integrate.py).  The step never
    writes into the arrays of the state it starts from: the first kick and
    the drift write new arrays, the migration gathers every field into new
    arrays, and only those are written afterwards (restart.LastGood keeps
    the previous state by reference and relies on it)."""
    clock = time.perf_counter
    t0 = clock()
    before = state.owned
    o = dataclasses.replace(before, **dict(zip(
        ("x", "y", "vx", "vy", "rho"),
        kick_drift(before.x, before.y, before.vx, before.vy, before.rho, before.ax, before.ay,
                   before.drho, before.kind, dt))))
    dom.rows_moved(before, o)
    for rigid, body in zip(prm.bodies, state.bodies):
        body.kick(rigid, prm.gy, dt)
        body.drift(dt)
    move_bodies(o, prm, state.bodies, dt)
    t1 = clock()
    o = state.owned = dom.migrate(o)
    t2 = clock()
    amax = compute_rates(dom, o, dt, prm, state.bodies)
    t3 = clock()
    tm = state.timings
    half_kick(o.vx, o.vy, o.rho, o.ax, o.ay, o.drho, o.kind, dt)
    for rigid, body in zip(prm.bodies, state.bodies):
        body.kick(rigid, prm.gy, dt)
    move_bodies(o, prm, state.bodies, 0.0)
    state.step += 1
    t4 = clock()
    if prm.correction in REINITIALISING and state.step % prm.correction_every == 0:
        correct_density(dom, o, prm)
    tm["density"] = tm.get("density", 0.0) + (clock() - t4)
    check_state(dom, o, prm)
    state.dt = next_dt(dom, o, amax, prm)
    tm["integrate"] = tm.get("integrate", 0.0) + (t1 - t0) + (t4 - t3)
    tm["migrate"] = tm.get("migrate", 0.0) + (t2 - t1)
    tm["rates"] = tm.get("rates", 0.0) + (t3 - t2)
