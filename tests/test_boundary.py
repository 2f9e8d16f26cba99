"""Wall dummy particles (psph.physics.boundary): Adami et al. (2012) eq. 27
reproduces a hydrostatic field exactly, the wall takes no tension
unless numerics.wall_tension is set, and the no-slip velocity (eqs. 22-23)
mirrors the fluid's through the wall."""
import numpy as np
import pytest
from mpi4py import MPI

from psph.parallel.comm import Comm
from psph.parallel.domain import StripDomain
from psph.particles import Particles
from psph.physics.boundary import extrapolate_boundary
from psph.physics.fluid import FLUID, WALL, eos_density
from psph.physics.kernels import kernel_w_array
from psph.physics.neighbours import Lattice

RHO0, G, DEPTH, DX = 1000.0, 9.81, 0.1, 0.01
B = 20.0**2 * RHO0 / 7.0


def _still_water_view():
    """A jittered fluid layer 0 <= y <= DEPTH on a lattice of wall particles
    3 layers deep below it and beside it up to 2 DEPTH, with the exact
    hydrostatic pressure rho0 g (DEPTH - y) and density rho0 in the fluid."""
    rng = np.random.default_rng(2)
    g = (np.arange(16) + 0.5) * DX
    fx, fy = (a.ravel() for a in np.meshgrid(g, g[g < DEPTH]))
    fx = fx + rng.uniform(-0.2, 0.2, fx.size) * DX
    fy = fy + rng.uniform(-0.2, 0.2, fy.size) * DX
    wx, wy = (a.ravel() for a in np.meshgrid((np.arange(-3, 19) + 0.5) * DX,
                                             (np.arange(-3, 20) + 0.5) * DX))
    beside = (wy < 0) | (wx < 0) | (wx > 16 * DX)
    wx, wy = wx[beside], wy[beside]
    x, y = np.concatenate([fx, wx]), np.concatenate([fy, wy])
    kind = np.concatenate([np.full(fx.size, FLUID), np.full(wx.size, WALL)]).astype(np.int8)
    n = x.size
    parts = Particles.from_arrays(x=x, y=y, rho=np.full(n, RHO0), m=np.full(n, RHO0 * DX * DX),
                                  kind=kind, gid=np.arange(n, dtype=np.int64))
    h = 1.5 * DX
    lat = Lattice.covering(-3 * DX, 19 * DX, -3 * DX, 20 * DX, 2 * h)
    dom = StripDomain(Comm(MPI.COMM_SELF), lat, 0.8, 0.1)
    owned = dom.distribute(parts)
    view = dom.build_view(owned, owned.vx, owned.vy, owned.rho)
    fluid = view.kind == FLUID
    view.p[fluid] = RHO0 * G * (DEPTH - view.y[fluid])
    return view, h


def _extrapolate(view, h, allow_tension):
    rho, p = view.rho.copy(), view.p.copy()
    zero = np.zeros(view.n)
    extrapolate_boundary(view.x, view.y, rho, p, view.kind, view.cell, view.cell_start,
                         view.ny, view.ncols, view.o0, view.o1, h, 0, 0.0, -G, zero, zero,
                         RHO0, B, 7.0, allow_tension, zero, zero, False, zero, zero)
    return rho, p


def _wet_walls(view, h):
    """Wall particles with a fluid particle within the kernel support."""
    wall = np.flatnonzero(view.kind == WALL)
    fluid = np.flatnonzero(view.kind == FLUID)
    d2 = (view.x[wall, None] - view.x[None, fluid]) ** 2 + (view.y[wall, None] - view.y[None, fluid]) ** 2
    wet = (d2 < 4 * h * h).any(axis=1)
    return wall[wet], wall[~wet]


def test_wall_pressure_is_the_hydrostatic_field():
    """With p_f linear in y and rho_f = rho0, eq. 27 gives p_w = rho0 g (DEPTH - y_w)
    exactly (the kernel-weighted mean of the fluid's y cancels), with or
    without tension for the walls below the surface; the density is the EOS's."""
    view, h = _still_water_view()
    wet, dry = _wet_walls(view, h)
    below = wet[view.y[wet] < DEPTH]
    for allow in (True, False):
        rho, p = _extrapolate(view, h, allow)
        exact = RHO0 * G * (DEPTH - view.y[below])
        np.testing.assert_allclose(p[below], exact, rtol=0, atol=1e-10 * RHO0 * G * DEPTH)
        np.testing.assert_array_equal(rho[below], [eos_density(v, RHO0, B, 7.0) for v in p[below]])
        assert np.all(p[dry] == 0.0) and np.all(rho[dry] == RHO0)


@pytest.mark.parametrize("allow_tension", [True, False])
def test_wall_above_the_surface_takes_tension_only_if_allowed(allow_tension):
    """Wall particles beside the tank above the water (y_w > DEPTH) but within
    the support of the surface fluid extrapolate to rho0 g (DEPTH - y_w) < 0:
    kept with numerics.wall_tension, clipped to p = 0, rho = rho0 without."""
    view, h = _still_water_view()
    wet, _ = _wet_walls(view, h)
    above = wet[view.y[wet] > DEPTH]
    assert above.size >= 4
    rho, p = _extrapolate(view, h, allow_tension)
    exact = RHO0 * G * (DEPTH - view.y[above])
    if allow_tension:
        np.testing.assert_allclose(p[above], exact, rtol=0, atol=1e-10 * RHO0 * G * DEPTH)
        assert np.all(rho[above] < RHO0)
    else:
        assert np.all(p[above] == 0.0) and np.all(rho[above] == RHO0)


@pytest.mark.parametrize("acc", [(3.0, 2.0), (-4.0, -5.0)])
def test_accelerating_wall_pressure_is_the_hydrostatic_field_of_its_frame(acc):
    """A wall moving with uniform acceleration a: in its frame the fluid at
    rest feels g - a, so the exact pressure is linear with gradient
    rho0 (g - a), p(x) = rho0 (g - a) . (x - x_s) (x_s on the tilted free
    surface p = 0).  Eq. 27 of Adami et al. (2012), as in
    psph.physics.boundary, p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f
    (x_w - x_f) W_wf] / sum_f W_wf, then gives p_w = p(x_w) exactly for any
    weights when rho_f = rho0 (p_f + rho0 (g - a) . (x_w - x_f) = p(x_w) term
    by term).  With tension allowed every wet wall must match; without, the
    positive ones match and the negative ones are 0 with rho0.

    Tolerance: p_w is a weighted mean of ~30 terms of size at most P =
    max |p| over the support, each rounded to ~eps P, so 64 eps P bounds the
    round-off.  A wrong sign of a_w (g + a), a missing a_w or a wrong wall
    index each change p_w by ~2 rho0 |a| h ~ 1e2 Pa."""
    view, h = _still_water_view()
    wet, dry = _wet_walls(view, h)
    ax, ay = acc
    gex, gey = 0.0 - ax, -G - ay  # g - a, with g = (0, -G)
    xs, ys = 0.08, DEPTH
    fluid = view.kind == FLUID
    view.p[fluid] = RHO0 * (gex * (view.x[fluid] - xs) + gey * (view.y[fluid] - ys))
    exact = RHO0 * (gex * (view.x[wet] - xs) + gey * (view.y[wet] - ys))
    assert np.any(exact > 0) and np.any(exact < 0)
    scale = np.max(np.abs(view.p[fluid])) + RHO0 * np.hypot(gex, gey) * 2 * h
    tol = 64 * np.finfo(float).eps * scale
    awx = np.full(view.o1 - view.o0, ax)
    awy = np.full(view.o1 - view.o0, ay)
    zero = np.zeros(view.n)
    for allow in (True, False):
        rho, p = view.rho.copy(), view.p.copy()
        extrapolate_boundary(view.x, view.y, rho, p, view.kind, view.cell, view.cell_start,
                             view.ny, view.ncols, view.o0, view.o1, h, 0, 0.0, -G, awx, awy,
                             RHO0, B, 7.0, allow, zero, zero, False, zero, zero)
        expect = exact if allow else np.maximum(exact, 0.0)
        print(f"a = {acc}, tension {allow}: max error {np.max(np.abs(p[wet] - expect)):.2e} Pa, "
              f"tolerance {tol:.2e} Pa")
        np.testing.assert_allclose(p[wet], expect, rtol=0, atol=tol)
        np.testing.assert_array_equal(rho[wet], [eos_density(v, RHO0, B, 7.0) for v in p[wet]])
        assert np.all(p[dry] == 0.0) and np.all(rho[dry] == RHO0)


@pytest.mark.parametrize("kernel", [0, 1])
def test_wall_pressure_equals_eq27_by_brute_force(kernel):
    """Eq. 27 term by term, all pairs in numpy, for a fluid that is not at
    rest: densities 2% off rho0 and random pressures (the hydrostatic tests
    above have rho_f = rho0, where rho_f and rho0 are the same), an
    accelerating wall, either kernel.  The walls first hold stale values
    (rho = 1234): a dry wall is reset to p = 0, rho = rho0 and a wet one
    gets its EOS density.  Tolerance: the sums of ~30 terms of size at most
    P (the largest |term|) each round to ~eps P, so 64 eps P bounds them."""
    view, h = _still_water_view()
    rng = np.random.default_rng(3)
    fluid = np.flatnonzero(view.kind == FLUID)
    view.rho[fluid] = RHO0 * (1.0 + rng.uniform(-0.02, 0.02, fluid.size))
    view.p[fluid] = rng.uniform(0.0, 2000.0, fluid.size)
    rho, p = view.rho.copy(), view.p.copy()
    rho[view.kind != FLUID] = 1234.0
    ax, ay = 1.5, -2.0
    awx, awy = np.full(view.o1 - view.o0, ax), np.full(view.o1 - view.o0, ay)
    zero = np.zeros(view.n)
    extrapolate_boundary(view.x, view.y, rho, p, view.kind, view.cell, view.cell_start,
                         view.ny, view.ncols, view.o0, view.o1, h, kernel, 0.0, -G, awx, awy,
                         RHO0, B, 7.0, True, zero, zero, False, zero, zero)
    wet, dry = _wet_walls(view, h)
    dx = view.x[wet, None] - view.x[None, fluid]
    dy = view.y[wet, None] - view.y[None, fluid]
    r = np.hypot(dx, dy)
    w = np.where(r < 2 * h, kernel_w_array(r, h, kernel), 0.0)
    rf = view.rho[fluid][None, :]
    exact = (w @ view.p[fluid] + (0.0 - ax) * np.sum(rf * dx * w, axis=1)
             + (-G - ay) * np.sum(rf * dy * w, axis=1)) / w.sum(axis=1)
    largest = np.max(np.abs(view.p[fluid])) + RHO0 * 1.02 * np.hypot(ax, G + ay) * 2 * h
    np.testing.assert_allclose(p[wet], exact, rtol=0, atol=64 * np.finfo(float).eps * largest)
    np.testing.assert_array_equal(rho[wet], [eos_density(v, RHO0, B, 7.0) for v in p[wet]])
    assert dry.size and np.all(p[dry] == 0.0) and np.all(rho[dry] == RHO0)


def _no_slip_velocity(view, h):
    wvx, wvy = view.vx.copy(), view.vy.copy()
    zero = np.zeros(view.n)
    extrapolate_boundary(view.x, view.y, view.rho.copy(), view.p.copy(), view.kind, view.cell,
                         view.cell_start, view.ny, view.ncols, view.o0, view.o1, h, 0, 0.0, -G,
                         zero, zero, RHO0, B, 7.0, False, view.vx, view.vy, True, wvx, wvy)
    return wvx, wvy


def test_no_slip_velocity_mirrors_a_uniform_stream():
    """Fluid moving at a uniform u past walls moving at v_w: every wet wall
    particle gets 2 v_w - u (the Shepard mean of a constant is that constant),
    so v_f - v_w is mirrored to -(v_f - v_w) and the mean of the two, the
    velocity on the wall surface, is the wall's; dry walls keep v_w and the
    fluid entries are untouched."""
    view, h = _still_water_view()
    fluid, wall = view.kind == FLUID, view.kind == WALL
    view.vx[fluid], view.vy[fluid] = 0.3, -0.1
    view.vx[wall], view.vy[wall] = 0.05, 0.02
    wvx, wvy = _no_slip_velocity(view, h)
    wet, dry = _wet_walls(view, h)
    np.testing.assert_allclose(wvx[wet], 2 * 0.05 - 0.3, rtol=0, atol=1e-15)
    np.testing.assert_allclose(wvy[wet], 2 * 0.02 + 0.1, rtol=0, atol=1e-15)
    assert np.all(wvx[dry] == 0.05) and np.all(wvy[dry] == 0.02)
    assert np.all(wvx[fluid] == view.vx[fluid]) and np.all(wvy[fluid] == view.vy[fluid])


def test_no_slip_velocity_equals_a_brute_force_shepard_mean():
    """Random fluid velocities, fixed walls: v_w = -sum_f v_f W_wf / sum_f W_wf
    over all fluid particles within the support (eqs. 22-23)."""
    view, h = _still_water_view()
    rng = np.random.default_rng(7)
    fluid = np.flatnonzero(view.kind == FLUID)
    view.vx[fluid], view.vy[fluid] = rng.normal(0.0, 1.0, (2, fluid.size))
    wvx, wvy = _no_slip_velocity(view, h)
    wet, _ = _wet_walls(view, h)
    r = np.hypot(view.x[wet, None] - view.x[None, fluid], view.y[wet, None] - view.y[None, fluid])
    w = np.where(r < 2 * h, kernel_w_array(r, h, 0), 0.0)
    for got, v in ((wvx, view.vx), (wvy, view.vy)):
        np.testing.assert_allclose(got[wet], -(w @ v[fluid]) / w.sum(axis=1), rtol=0, atol=1e-13)
