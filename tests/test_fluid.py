"""EOS and the fluid rates: round trip and conservation properties."""
import numpy as np
import pytest

from clouds import cloud_view
from psph.physics.fluid import (FLUID, PRESSURE_FORMS, WALL_RIGID, WALL_VELOCITIES, eos_density,
                                eos_pressure, fluid_rates)


@pytest.mark.parametrize("gamma", [1.0, 3.0, 7.0, 7.5])
def test_eos_is_tait_for_any_gamma(gamma):
    """p = B((rho/rho0)^gamma - 1): gamma = 7 by products (x^4 x^2 x), any
    other gamma by pow(); both equal numpy's power to round-off."""
    rho0, c0 = 1000.0, 30.0
    b = c0**2 * rho0 / gamma
    rho = np.linspace(0.97, 1.03, 61) * rho0
    p = np.zeros_like(rho)
    eos_pressure(rho, np.zeros(rho.size, np.int8), rho0, b, gamma, p)
    np.testing.assert_allclose(p, b * ((rho / rho0) ** gamma - 1.0), rtol=1e-12, atol=1e-12 * b)


@pytest.mark.parametrize("gamma", [7.0, 7.5])
def test_eos_round_trip(gamma):
    rho0, c0 = 1000.0, 30.0
    b = c0**2 * rho0 / gamma
    rho = np.linspace(0.97, 1.03, 61) * rho0
    p = np.zeros_like(rho)
    eos_pressure(rho, np.zeros(rho.size, np.int8), rho0, b, gamma, p)
    back = np.array([eos_density(pk, rho0, b, gamma) for pk in p])
    # the power and its inverse each round to about one ulp (2.2e-16), and
    # the 1/gamma root does not amplify it: 10 ulps is a round-off bound
    np.testing.assert_allclose(back, rho, rtol=4e-16 * 10)
    assert p[30] == 0.0  # rho = rho0 <=> p = 0
    assert np.all(np.diff(p) > 0)


@pytest.mark.parametrize("form", list(PRESSURE_FORMS))
def test_pair_forces_conserve_momentum(form):
    """Without gravity and walls the pair forces are antisymmetric, so
    sum_i m_i a_i = 0 up to round-off (pressure, artificial and laminar viscosity)."""
    owned, view, h = cloud_view(3)
    ax, ay, dr = (np.zeros(owned.n) for _ in range(3))
    fluid_rates(view.x, view.y, view.vx, view.vy, view.rho, view.p, view.m, view.kind,
                view.cell, view.cell_start, view.ny, view.ncols, view.o0, view.o1,
                h, 0, 30.0, 0.1, 1e-3, 0.0, 0.0, PRESSURE_FORMS[form], 0.0, WALL_RIGID,
                view.vx, view.vy, ax, ay, dr)
    fx, fy = owned.m * ax, owned.m * ay
    scale = np.sum(np.abs(fx)) + np.sum(np.abs(fy))
    assert scale > 0
    assert abs(fx.sum()) < 1e-12 * scale and abs(fy.sum()) < 1e-12 * scale
    assert np.all(owned.kind == FLUID)


def _rates_by_formula(x, y, vx, vy, rho, p, m, kind, h, kernel, c0, alpha, nu, form, delta,
                      viscous_dv=None):
    """The module docstring's equations over all pairs, in plain numpy;
    ``viscous_dv(dvx, dvy)`` gives the v_ij of the viscous terms (default:
    v_ij itself)."""
    from psph.physics.kernels import kernel_dwdr_over_r_array
    dx, dy = x[:, None] - x[None, :], y[:, None] - y[None, :]
    r2 = dx * dx + dy * dy
    near = (r2 < 4 * h * h) & ~np.eye(x.size, dtype=bool)
    f = np.where(near, kernel_dwdr_over_r_array(np.sqrt(r2), h, kernel), 0.0)
    gwx, gwy = f * dx, f * dy
    dvx, dvy = vx[:, None] - vx[None, :], vy[:, None] - vy[None, :]
    drho = rho * np.sum(m[None, :] / rho[None, :] * (dvx * gwx + dvy * gwy), axis=1)
    if viscous_dv is not None:
        dvx, dvy = viscous_dv(dvx, dvy)
    ri, rj = rho[:, None], rho[None, :]
    eta2 = 0.01 * h * h
    pij = (p[:, None] / ri**2 + p[None, :] / rj**2 if form == "monaghan"
           else (p[:, None] + p[None, :]) / (ri * rj))
    vr = dvx * dx + dvy * dy
    pij = pij - np.where(vr < 0, 2 * alpha * h * c0 * vr / ((ri + rj) * (r2 + eta2)), 0.0)
    lam = m[None, :] * nu * (ri + rj) / (ri * rj) * (dx * gwx + dy * gwy) / (r2 + eta2)
    ax = np.sum(-m[None, :] * pij * gwx + lam * dvx, axis=1)
    ay = np.sum(-m[None, :] * pij * gwy + lam * dvy, axis=1)
    fluid_j = (kind == FLUID)[None, :]
    drho += 2 * delta * h * c0 * np.sum(np.where(fluid_j, 2 * (rj - ri) * -(dx * gwx + dy * gwy)
                                                 / (r2 + eta2) * m[None, :] / rj, 0.0), axis=1) / 2
    return ax, ay, drho


@pytest.mark.parametrize("kernel", [0, 1])
@pytest.mark.parametrize("form", list(PRESSURE_FORMS))
@pytest.mark.parametrize("delta", [0.0, 0.1])
def test_rates_equal_the_formulas(kernel, form, delta):
    """fluid_rates (cell lists, one division per pair, branch-free artificial
    viscosity) equals a direct all-pairs evaluation of the documented equations."""
    o, view, h = cloud_view(5)
    c0, alpha, nu = 30.0, 0.1, 1e-3
    gx, gy = 0.3, -9.81  # gravity's x component too (the solver passes 0)
    ax, ay, dr = (np.zeros(o.n) for _ in range(3))
    amax2 = fluid_rates(view.x, view.y, view.vx, view.vy, view.rho, view.p, view.m, view.kind,
                        view.cell, view.cell_start, view.ny, view.ncols, view.o0, view.o1,
                        h, kernel, c0, alpha, nu, gx, gy, PRESSURE_FORMS[form], delta, WALL_RIGID,
                        view.vx, view.vy, ax, ay, dr)
    ex, ey, er = _rates_by_formula(o.x, o.y, o.vx, o.vy, o.rho, view.p[view.o0:view.o1], o.m,
                                   o.kind, h, kernel, c0, alpha, nu, form, delta)
    scale = np.max(np.abs(np.concatenate([ex, ey])))
    np.testing.assert_allclose(ax, ex + gx, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(ay, ey + gy, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(dr, er, rtol=0, atol=1e-12 * np.max(np.abs(er)))
    # the time step's force limit sqrt(h/|a|max) takes the returned largest |a|^2
    assert amax2 == np.max(ax * ax + ay * ay)


@pytest.mark.parametrize("delta", [0.0, 0.1])
@pytest.mark.parametrize("wall_velocity", list(WALL_VELOCITIES))
def test_wall_velocity_in_the_viscous_terms_equals_the_formulas(wall_velocity, delta):
    """A cloud with 30% wall particles that move: the fluid particles' rates
    equal the formulas with, in the viscous terms of a fluid-wall pair, the
    wall's own velocity (rigid), any given no-slip velocity w_j (noslip:
    v_i - w_j) or nothing (freeslip); continuity keeps the own velocity;
    the delta-SPH diffusion acts between fluid particles only (the walls'
    densities, 5% above the fluid's here, do not diffuse into it)."""
    o, view, h = cloud_view(5, wall_fraction=0.3)
    wall = view.kind != FLUID
    rng = np.random.default_rng(5)
    view.vx[wall], view.vy[wall] = rng.normal(0.0, 0.5, (2, np.count_nonzero(wall)))
    view.p[wall] = rng.uniform(0.0, 2000.0, np.count_nonzero(wall))
    view.rho[wall] = 1050.0
    wvx, wvy = view.vx.copy(), view.vy.copy()
    wvx[wall], wvy[wall] = rng.normal(0.0, 1.0, (2, np.count_nonzero(wall)))
    c0, alpha, nu = 30.0, 0.1, 1e-3
    ax, ay, dr = (np.zeros(o.n) for _ in range(3))
    fluid_rates(view.x, view.y, view.vx, view.vy, view.rho, view.p, view.m, view.kind,
                view.cell, view.cell_start, view.ny, view.ncols, view.o0, view.o1,
                h, 0, c0, alpha, nu, 0.0, 0.0, PRESSURE_FORMS["monaghan"], delta,
                WALL_VELOCITIES[wall_velocity],
                wvx, wvy, ax, ay, dr)
    sl = slice(view.o0, view.o1)
    with_wall = (view.kind[sl] != FLUID)[None, :]

    def viscous_dv(dvx, dvy):
        if wall_velocity == "noslip":
            w = wvx[sl], wvy[sl]
            return (np.where(with_wall, w[0][:, None] - w[0][None, :], dvx),
                    np.where(with_wall, w[1][:, None] - w[1][None, :], dvy))
        if wall_velocity == "freeslip":
            return np.where(with_wall, 0.0, dvx), np.where(with_wall, 0.0, dvy)
        return dvx, dvy

    ex, ey, er = _rates_by_formula(view.x[sl], view.y[sl], view.vx[sl], view.vy[sl],
                                   view.rho[sl], view.p[sl], view.m[sl], view.kind[sl], h, 0,
                                   c0, alpha, nu, "monaghan", delta, viscous_dv)
    fluid = view.kind[sl] == FLUID
    scale = np.max(np.abs(np.concatenate([ex[fluid], ey[fluid]])))
    np.testing.assert_allclose(ax[fluid], ex[fluid], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(ay[fluid], ey[fluid], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(dr[fluid], er[fluid], rtol=0, atol=1e-12 * np.max(np.abs(er)))


@pytest.mark.parametrize("delta", [0.0, 0.1])
def test_strip_with_ghosts_gives_bit_identical_rates(delta):
    """The pair-once traversal is what rank-count independence rests on: a
    strip of columns with its ghost columns yields, for its own particles,
    rates bit-identical to those of the whole domain (walls included)."""
    _, view, h = cloud_view(11, wall_fraction=0.15)
    assert np.any(view.kind != FLUID)
    view.p[view.kind != FLUID] = 50.0 * view.y[view.kind != FLUID]

    def rates(v):
        out = [np.zeros(v.o1 - v.o0) for _ in range(3)]
        fluid_rates(v.x, v.y, v.vx, v.vy, v.rho, v.p, v.m, v.kind, v.cell, v.cell_start, v.ny,
                    v.ncols, v.o0, v.o1, h, 0, 30.0, 0.1, 1e-3, 0.0, -9.81, 0, delta, WALL_RIGID,
                    v.vx, v.vy, *out)
        return np.array(out)

    whole = rates(view)
    assert view.ncols >= 6
    for c1, c2 in [(0, 3), (3, view.ncols), (2, 4), (1, view.ncols - 1)]:
        part = view.strip(c1, c2)  # what a rank owning columns [c1, c2) holds, ghosts included
        assert part.o1 > part.o0
        begin, end = (int(view.cell_start[c * view.ny]) - view.o0 for c in (c1, c2))
        np.testing.assert_array_equal(part.gid[part.o0:part.o1], view.gid[view.o0 + begin:view.o0 + end])
        np.testing.assert_array_equal(rates(part), whole[:, begin:end])
