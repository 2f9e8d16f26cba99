"""Density corrections: PAEI properties against brute force, Shepard."""
import numpy as np
import pytest
from mpi4py import MPI

from psph.parallel.comm import Comm
from psph.parallel.domain import HALO_COLUMNS, StripDomain
from psph.particles import Particles
from psph.physics.density import paei_density, paei_weights, shepard_density
from psph.physics.kernels import CUBIC_SPLINE, WENDLAND_C2, kernel_w_array
from psph.physics.neighbours import Lattice

DX = 0.01
H = 1.5 * DX


def lattice_block(nx=30, ny=20, walls=True, seed=0, jitter=0.0):
    """A fluid block on [0, nx dx] x [0, ny dx] with optional wall layers left
    and below (a corner), free surface on top and right."""
    rng = np.random.default_rng(seed)
    g = lambda n: (np.arange(n) + 0.5) * DX
    fx, fy = (a.ravel() for a in np.meshgrid(g(nx), g(ny)))
    fx = fx + rng.uniform(-jitter, jitter, fx.size) * DX
    fy = fy + rng.uniform(-jitter, jitter, fy.size) * DX
    kinds = [np.zeros(fx.size, np.int8)]
    xs, ys = [fx], [fy]
    if walls:
        wx, wy = (a.ravel() for a in np.meshgrid(-g(3)[::-1], g(ny)))
        bx, by = (a.ravel() for a in np.meshgrid(np.concatenate([-g(3)[::-1], g(nx)]), -g(3)))
        xs += [wx, bx]
        ys += [wy, by]
        kinds += [np.ones(wx.size, np.int8), np.ones(bx.size, np.int8)]
    x, y, kind = np.concatenate(xs), np.concatenate(ys), np.concatenate(kinds)
    n = x.size
    return Particles.from_arrays(x=x, y=y, rho=np.full(n, 1000.0), m=np.full(n, 1000.0 * DX * DX),
                                 kind=kind, gid=rng.permutation(n).astype(np.int64))


def view_of(parts, radius):
    lat = Lattice.covering(-4 * DX, 40 * DX, -4 * DX, 30 * DX, radius / HALO_COLUMNS)
    dom = StripDomain(Comm(MPI.COMM_SELF), lat, 0.3, 0.1)
    owned = dom.distribute(parts)
    return owned, dom.build_view(owned, owned.vx, owned.vy, owned.rho)


def run_paei(view, a, boundary):
    out = np.empty(view.o1 - view.o0)
    paei_density(view.x, view.y, view.rho, view.m, view.kind, view.cell, view.cell_start,
                 view.ny, view.ncols, view.x0, view.y0, view.cs, view.o0, view.o1, a, boundary,
                 out)
    return out


def brute_members(view, i, a, boundary):
    inside = (np.abs(view.x - view.x[i]) <= a) & (np.abs(view.y - view.y[i]) <= a)
    if not boundary:
        inside &= view.kind == 0
    return np.nonzero(inside)[0]


@pytest.mark.parametrize("boundary", [False, True])
@pytest.mark.parametrize("half_width_h", [1.0, 2.0])
def test_uniform_density_reproduced_to_round_off(boundary, half_width_h):
    parts = lattice_block(jitter=0.3)
    a = half_width_h * H
    owned, view = view_of(parts, max(a, 2 * H))
    view.rho[:] = 1012.345
    out = run_paei(view, a, boundary)
    fluid = owned.kind == 0
    # interior, free surface (top, right) and the wall corner are all in the block
    assert np.max(np.abs(out[fluid] - 1012.345)) <= 4 * np.spacing(1012.345)


@pytest.mark.parametrize("boundary", [False, True])
def test_matches_brute_force_and_is_convex(boundary):
    rng = np.random.default_rng(4)
    parts = lattice_block(jitter=0.25, seed=4)
    a = 1.3 * H
    owned, view = view_of(parts, 2 * H)
    view.rho[:] = 1000.0 * (1 + rng.uniform(-0.01, 0.01, view.n))
    out = run_paei(view, a, boundary)
    for i in range(view.o0, view.o1, 5):
        if view.kind[i] != 0:
            continue
        members = brute_members(view, i, a, boundary)
        w = paei_weights(view.x, view.y, view.m, i, members, a)
        assert np.all(w >= 0) and abs(w.sum() - 1) < 1e-14
        assert out[i - view.o0] == pytest.approx(np.dot(w, view.rho[members]), rel=1e-14)
        lo, hi = view.rho[members].min(), view.rho[members].max()
        assert lo - 1e-9 <= out[i - view.o0] <= hi + 1e-9


def test_noise_reduction_factor_from_the_weights():
    """iid noise of variance sigma^2 becomes noise of variance sigma^2
    sum_k w_k^2 (w: the particle's PAEI weights), exactly in expectation:
    over R noise fields the measured factor sqrt(sum (rho - rho0)^2 /
    sum noise^2) over the interior must match sqrt(mean_i sum_k w_ik^2).
    Statistical tolerance: R = 40 fields of ~300 independent elements give
    ~12,000 independent samples, a relative error of the variance of
    sqrt(2/12000) = 1.3%, of the factor 0.65%: 3% is 4.6 sigma."""
    rng = np.random.default_rng(8)
    parts = lattice_block(nx=36, ny=28, walls=False, seed=8)
    a = 1.0 * H
    owned, view = view_of(parts, 2 * H)
    interior = np.nonzero((view.x > 4 * DX) & (view.x < 32 * DX) & (view.y > 4 * DX) & (view.y < 24 * DX))[0]
    interior = interior[(interior >= view.o0) & (interior < view.o1)]
    smoothed = raw = 0.0
    for _ in range(40):
        noise = rng.uniform(-0.01, 0.01, view.n) * 1000.0  # amplitude 1 %
        view.rho[:] = 1000.0 + noise
        out = run_paei(view, a, False)
        smoothed += np.sum((out[interior - view.o0] - 1000.0) ** 2)
        raw += np.sum(noise[interior] ** 2)
    measured = np.sqrt(smoothed / raw)
    predicted = np.sqrt(np.mean([np.sum(paei_weights(view.x, view.y, view.m, i,
                                                     brute_members(view, i, a, False), a) ** 2)
                                 for i in interior]))
    print(f"PAEI noise reduction: measured {measured:.4f}, predicted {predicted:.4f}")
    assert measured == pytest.approx(predicted, rel=0.03)


def test_shepard_reproduces_uniform_density():
    parts = lattice_block(jitter=0.3)
    owned, view = view_of(parts, 2 * H)
    view.rho[:] = 998.0
    out = np.empty(owned.n)
    shepard_density(view.x, view.y, view.rho, view.m, view.kind, view.cell, view.cell_start,
                    view.ny, view.ncols, view.o0, view.o1, H, 0, out)
    fluid = owned.kind == 0
    assert np.max(np.abs(out[fluid] - 998.0)) <= 8 * np.spacing(998.0)


def shepard_reference(view, i, h, kernel):
    """Shepard re-initialisation at view particle i from every particle of
    the view (no cell lists): rho_i = sum_k m_k W_ik / sum_k (m_k/rho_k) W_ik
    over the fluid particles k within the support 2h, i included
    (psph.physics.density docstring; Colagrossi & Landrini 2003, eq. 22)."""
    r = np.hypot(view.x - view.x[i], view.y - view.y[i])
    near = (view.kind == 0) & (r < 2 * h)
    w = kernel_w_array(r[near], h, kernel)
    return np.sum(view.m[near] * w) / np.sum(view.m[near] / view.rho[near] * w)


@pytest.mark.parametrize("kernel", [WENDLAND_C2, CUBIC_SPLINE])
def test_shepard_matches_brute_force_on_a_non_uniform_field(kernel):
    """Jittered positions, a density with a gradient plus 1 % noise and
    masses varying by +-20 %, next to walls (which must not take part) and a
    free surface: every fluid particle's Shepard density equals the
    all-particles reference.  Tolerance: both are ratios of sums of ~30
    positive terms, taken in different orders; each sum is then accurate to
    ~30 eps relative, so 1e-13 relative is a round-off bound (a lost or
    extra neighbour, or the other kernel, changes the result by ~1e-4..1e-3
    relative: the field varies by ~1 % over the support)."""
    rng = np.random.default_rng(21)
    parts = lattice_block(jitter=0.3, seed=21)
    owned, view = view_of(parts, 2 * H)
    view.rho[:] = 1000.0 * (1 + 0.02 * view.y / (20 * DX) + rng.uniform(-0.01, 0.01, view.n))
    view.rho[view.kind != 0] = 1100.0  # walls far off the fluid's density: using them shows
    view.m[:] = 1000.0 * DX * DX * (1 + rng.uniform(-0.2, 0.2, view.n))
    out = np.empty(view.o1 - view.o0)
    shepard_density(view.x, view.y, view.rho, view.m, view.kind, view.cell, view.cell_start,
                    view.ny, view.ncols, view.o0, view.o1, H, kernel, out)
    fluid = np.nonzero(view.kind[view.o0:view.o1] == 0)[0] + view.o0
    wall = np.nonzero(view.kind[view.o0:view.o1] != 0)[0] + view.o0
    assert fluid.size > 500 and wall.size > 100
    ref = np.array([shepard_reference(view, i, H, kernel) for i in fluid])
    np.testing.assert_allclose(out[fluid - view.o0], ref, rtol=1e-13, atol=0)
    # a boundary particle keeps its density
    assert np.array_equal(out[wall - view.o0], view.rho[wall])
    # the field is not uniform, so the filter actually changed it (else the test is void)
    assert np.max(np.abs(ref / view.rho[fluid] - 1)) > 1e-3


def paei_reference(view, i, a, boundary):
    """PAEI at view particle i from every particle of the view (no cell
    lists), with the kernel's own membership test (r = (x_k - x_i)/a in
    [-1, 1], s likewise)."""
    r = (view.x - view.x[i]) * (1.0 / a)
    s = (view.y - view.y[i]) * (1.0 / a)
    inside = (r >= -1) & (r <= 1) & (s >= -1) & (s <= 1)
    if not boundary:
        inside &= view.kind == 0
    r, s, mk, rk = r[inside], s[inside], view.m[inside], view.rho[inside]
    h = 0.25 * np.array([(1 - r) * (1 - s), (1 + r) * (1 - s), (1 + r) * (1 + s), (1 - r) * (1 + s)])
    return 0.25 * np.sum((h * mk * rk).sum(axis=1) / (h * mk).sum(axis=1))


@pytest.mark.parametrize("boundary", [False, True])
def test_members_on_cell_edges_are_not_lost(boundary):
    """The kernel scans only the cells an element's square meets.  With the
    particles on a grid of spacing a/2 aligned with the cells (a = cs/2),
    element edges fall on cell faces and many members sit exactly on them;
    each fluid particle's result must equal the all-particles reference (a
    lost member changes it by about 1e-3 of rho)."""
    rng = np.random.default_rng(11)
    cs = 2 * H
    lat = Lattice.covering(-4 * DX, 40 * DX, -4 * DX, 30 * DX, cs)
    a = cs / 2
    gx = lat.x0 + np.arange(2, 4 * 14) * (a / 2)
    gy = lat.y0 + np.arange(2, 4 * 9) * (a / 2)
    x, y = (v.ravel() for v in np.meshgrid(gx, gy))
    kind = np.where((x < 0) | (y < 0), 1, 0).astype(np.int8)
    n = x.size
    parts = Particles.from_arrays(x=x, y=y, rho=1000.0 * (1 + rng.uniform(-0.01, 0.01, n)),
                                  m=np.full(n, 1000.0 * DX * DX), kind=kind,
                                  gid=rng.permutation(n).astype(np.int64))
    dom = StripDomain(Comm(MPI.COMM_SELF), lat, 0.3, 0.1)
    owned = dom.distribute(parts)
    view = dom.build_view(owned, owned.vx, owned.vy, owned.rho)
    out = run_paei(view, a, boundary)
    fluid = np.nonzero(view.kind[view.o0:view.o1] == 0)[0] + view.o0
    ref = np.array([paei_reference(view, i, a, boundary) for i in fluid])
    np.testing.assert_allclose(out[fluid - view.o0], ref, rtol=1e-13, atol=0)


def test_paei_free_surface_bias_on_the_hydrostatic_start():
    """At the free surface the element is half filled.  On a linear field
    the bilinear weights give the top row (half-width 1.5 dx: its members
    lie in the rows s = 0 and s = -2/3, all above s = -1 closed, none
    above): top nodes (3 rho_0 + rho_1)/4, bottom nodes (3 rho_0 + 5
    rho_1)/8, centre (9 rho_0 + 7 rho_1)/16, so the top row moves by 7/16
    of the one-row step rho_1 - rho_0: a pressure rise of 7/16 rho0 g dx.
    Interior rows, with members on both sides, keep a linear field.  One
    pass of the solver's correction on the default hydrostatic start."""
    from physics_runs import case_config
    from psph.runner import set_up
    from psph.solver import correct_density, initialise

    cfg = case_config("hydrostatic")
    setup, dom, prm = set_up(cfg, Comm(MPI.COMM_SELF))
    assert prm.paei_half_width == pytest.approx(1.5 * cfg.numerics.dx)  # the case in point
    o = initialise(dom, setup.particles, prm).owned
    before = o.rho.copy()
    correct_density(dom, o, prm)
    pressure = lambda rho: prm.b * ((rho / prm.rho0) ** prm.gamma - 1.0)
    dp = pressure(o.rho) - pressure(before)
    dx, g = cfg.numerics.dx, cfg.fluid.gravity
    away = (o.kind == 0) & (o.x > 4 * dx) & (o.x < cfg.tank.width - 4 * dx)  # no wall in the element
    top = away & (o.y > cfg.tank.water_depth - dx)
    inner = away & (o.y < cfg.tank.water_depth - 3 * dx) & (o.y > 4 * dx)
    # to first order in the density step (the Tait EOS and the masses rho dx^2 are not linear)
    assert dp[top] == pytest.approx(7 / 16 * cfg.fluid.rho0 * g * dx, rel=1e-3)
    assert np.abs(dp[inner]).max() < 1e-3 * cfg.fluid.rho0 * g * dx
