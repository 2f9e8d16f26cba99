"""Rigid-body kinematics and the fluid <-> body momentum exchange
(psph.physics.body, DESIGN section 5)."""
import math

import numpy as np
import pytest

from clouds import cloud_view
from psph.physics.body import (BodyState, RigidBody, body_particle_forces, place_body_particles,
                               rigid_accelerations)
from psph.physics.fluid import BODY, FLUID, PRESSURE_FORMS, WALL_VELOCITIES, fluid_rates

# A body moving with constant A and alpha from (G0, theta0, V0, omega0):
G0, THETA0, V0, OMEGA0 = (0.3, -0.2), 0.4, (0.7, -0.5), 1.3
A, ALPHA = (-2.0, 3.0), -4.0


def state_at(t: float) -> BodyState:
    return BodyState(x=G0[0] + V0[0] * t + 0.5 * A[0] * t * t,
                     y=G0[1] + V0[1] * t + 0.5 * A[1] * t * t,
                     theta=THETA0 + OMEGA0 * t + 0.5 * ALPHA * t * t,
                     vx=V0[0] + A[0] * t, vy=V0[1] + A[1] * t, omega=OMEGA0 + ALPHA * t)


def placed(t: float, bx: np.ndarray, by: np.ndarray):
    """(x, y, vx, vy) of the body particles with offsets (bx, by) at time t."""
    s = state_at(t)
    x, y, vx, vy = (np.zeros(bx.size) for _ in range(4))
    place_body_particles(x, y, vx, vy, bx, by, np.ones(bx.size, bool), s, (s.vx, s.vy, s.omega))
    return x, y, vx, vy


@pytest.fixture
def offsets():
    rng = np.random.default_rng(7)
    return rng.uniform(-0.5, 0.5, 40), rng.uniform(-0.3, 0.3, 40)


def test_placement_is_the_rotation_of_the_offsets(offsets):
    """|r| = |xi| and the angle from xi to r is theta: the body is rigid and
    turned counter-clockwise by theta about G."""
    bx, by = offsets
    x, y, _, _ = placed(0.0, bx, by)
    rx, ry = x - G0[0], y - G0[1]
    np.testing.assert_allclose(np.hypot(rx, ry), np.hypot(bx, by), rtol=1e-14)
    turn = np.angle(np.exp(1j * (np.arctan2(ry, rx) - np.arctan2(by, bx))))
    np.testing.assert_allclose(turn, THETA0, rtol=0, atol=1e-13)


def test_velocities_and_accelerations_are_the_time_derivatives(offsets):
    """v = V + omega e_z x r and a = A + alpha e_z x r - omega^2 r equal the
    central differences of the placed positions and velocities along the
    trajectory.  Step eps = 1e-4 s: truncation eps^2/6 |x'''| ~ 1e-8 (|x'''| is
    O(10) here), round-off 1e-16/eps ~ 1e-12, so 1e-6 of the scale is safe."""
    bx, by = offsets
    eps = 1e-4
    xp, yp, vxp, vyp = placed(eps, bx, by)
    xm, ym, vxm, vym = placed(-eps, bx, by)
    x, y, vx, vy = placed(0.0, bx, by)
    scale = np.max(np.abs(np.concatenate([vx, vy])))
    np.testing.assert_allclose(vx, (xp - xm) / (2 * eps), rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(vy, (yp - ym) / (2 * eps), rtol=0, atol=1e-6 * scale)
    ax, ay = np.zeros(bx.size), np.zeros(bx.size)
    rigid_accelerations(x, y, np.ones(bx.size, bool), state_at(0.0), (A[0], A[1], ALPHA), ax, ay)
    scale = np.max(np.abs(np.concatenate([ax, ay])))
    np.testing.assert_allclose(ax, (vxp - vxm) / (2 * eps), rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(ay, (vyp - vym) / (2 * eps), rtol=0, atol=1e-6 * scale)


def test_kick_drift_kick_is_exact_for_a_constant_load():
    """With a constant force and torque the half kicks and the drift
    integrate x = x0 + V0 t + A t^2/2 exactly (the scheme is exact for
    quadratics); only round-off remains after 100 steps."""
    body = RigidBody(mass=2.0, inertia=0.5)
    gy = -9.81
    s = state_at(0.0)
    s.fx, s.fy, s.torque = A[0] * body.mass, (A[1] - gy) * body.mass, ALPHA * body.inertia
    dt, n = 1e-3, 100
    for _ in range(n):
        s.kick(body, gy, dt)
        s.drift(dt)
        s.kick(body, gy, dt)
    exact = state_at(n * dt)
    for name in ("x", "y", "theta", "vx", "vy", "omega"):
        assert getattr(s, name) == pytest.approx(getattr(exact, name), rel=1e-12, abs=1e-13), name


def test_a_fixed_body_does_not_move():
    body = RigidBody(mass=2.0, inertia=0.5, fixed=True)
    s = BodyState(x=1.0, y=2.0, theta=0.1, fx=5.0, fy=-3.0, torque=2.0)
    assert s.acceleration(body, -9.81) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("kernel", [0, 1])
@pytest.mark.parametrize("wall_velocity", list(WALL_VELOCITIES))
@pytest.mark.parametrize("form", list(PRESSURE_FORMS))
def test_the_body_takes_the_reaction_of_the_fluid(form, wall_velocity, kernel):
    """A jittered cloud, a third of it body particles, no gravity: the pair
    forces between fluid particles cancel, so sum_i m_i a_i over the fluid
    plus the force on the body particles (pressure, artificial and laminar
    viscosity, with each choice of the body particles' viscous velocity) is
    zero to round-off (Newton's third law), with either kernel (a body force
    with the Wendland gradient whatever the kernel would pass with one only)."""
    owned, view, h = cloud_view(11, wall_fraction=1 / 3, boundary_kind=BODY)
    rng = np.random.default_rng(11)
    body = view.kind == BODY
    view.p[body] = rng.uniform(0.0, 2000.0, np.count_nonzero(body))  # any extrapolated value
    wvx, wvy = view.vx.copy(), view.vy.copy()  # any no-slip velocities
    wvx[body], wvy[body] = rng.normal(0.0, 1.0, (2, np.count_nonzero(body)))
    wall = (WALL_VELOCITIES[wall_velocity], wvx, wvy)
    args = (view.x, view.y, view.vx, view.vy, view.rho, view.p, view.m, view.kind,
            view.cell, view.cell_start, view.ny, view.ncols, view.o0, view.o1)
    ax, ay, dr = (np.zeros(owned.n) for _ in range(3))
    fluid_rates(*args, h, kernel, 30.0, 0.1, 1e-3, 0.0, 0.0, PRESSURE_FORMS[form], 0.0, *wall, ax, ay, dr)
    fx, fy = np.zeros(owned.n), np.zeros(owned.n)
    body_particle_forces(*args, h, kernel, 30.0, 0.1, 1e-3, PRESSURE_FORMS[form], *wall, fx, fy)
    fluid = owned.kind == FLUID
    assert np.all(fx[fluid] == 0.0) and np.all(ax[~fluid] == 0.0)
    on_fluid = (math.fsum(owned.m[fluid] * ax[fluid]), math.fsum(owned.m[fluid] * ay[fluid]))
    on_body = (math.fsum(fx), math.fsum(fy))
    scale = np.sum(np.abs(owned.m * ax)) + np.sum(np.abs(owned.m * ay))
    assert abs(on_body[0]) > 1e-3 * scale  # the body does carry a load
    assert abs(on_fluid[0] + on_body[0]) < 1e-12 * scale
    assert abs(on_fluid[1] + on_body[1]) < 1e-12 * scale


def test_body_particles_take_load_from_the_fluid_only():
    """A cloud of body particles alone (random velocities and pressures, a
    laminar viscosity): no fluid, so no particle carries a load.  Pairs of
    two body particles are internal to the rigid body; their pressure terms
    cancel in the total, but their viscous terms would give a rotating body
    a spurious torque and every particle a load."""
    owned, view, h = cloud_view(12, wall_fraction=1.0, boundary_kind=BODY)
    rng = np.random.default_rng(12)
    assert np.all(view.kind == BODY)
    view.p[:] = rng.uniform(0.0, 2000.0, view.n)
    args = (view.x, view.y, view.vx, view.vy, view.rho, view.p, view.m, view.kind,
            view.cell, view.cell_start, view.ny, view.ncols, view.o0, view.o1)
    fx, fy = np.zeros(owned.n), np.zeros(owned.n)
    body_particle_forces(*args, h, 0, 30.0, 0.1, 1e-3, PRESSURE_FORMS["monaghan"],
                         WALL_VELOCITIES["rigid"], view.vx, view.vy, fx, fy)
    assert np.all(fx == 0.0) and np.all(fy == 0.0)
