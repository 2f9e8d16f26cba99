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


def run_paei(view, a, boundary, linear=False):
    out = np.empty(view.o1 - view.o0)
    paei_density(view.x, view.y, view.rho, view.m, view.kind, view.cell, view.cell_start,
                 view.ny, view.ncols, view.x0, view.y0, view.cs, view.o0, view.o1, a, boundary,
                 linear, out)
    return out


def brute_members(view, i, a, boundary):
    inside = (np.abs(view.x - view.x[i]) <= a) & (np.abs(view.y - view.y[i]) <= a)
    if not boundary:
        inside &= view.kind == 0
    return np.nonzero(inside)[0]


@pytest.mark.parametrize("linear", [False, True])
@pytest.mark.parametrize("boundary", [False, True])
@pytest.mark.parametrize("half_width_h", [1.0, 2.0])
def test_uniform_density_reproduced_to_round_off(boundary, half_width_h, linear):
    parts = lattice_block(jitter=0.3)
    a = half_width_h * H
    owned, view = view_of(parts, max(a, 2 * H))
    view.rho[:] = 1012.345
    out = run_paei(view, a, boundary, linear)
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


@pytest.mark.parametrize("linear", [False, True])
def test_noise_reduction_factor_from_the_weights(linear):
    """iid noise of variance sigma^2 becomes noise of variance sigma^2
    sum_k w_k^2 (w: the particle's PAEI weights), exactly in expectation:
    over R noise fields the measured factor sqrt(sum (rho - rho0)^2 /
    sum noise^2) over the interior must match sqrt(mean_i sum_k w_ik^2).
    Statistical tolerance: R = 40 fields of ~300 independent elements give
    ~12,000 independent samples, a relative error of the variance of
    sqrt(2/12000) = 1.3%, of the factor 0.65%: 3% is 4.6 sigma.  The linear
    fit has the same factor inside a regular lattice: every element there
    is symmetric (r_bar = s_bar = 0), where the fit's value is the average."""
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
        out = run_paei(view, a, False, linear)
        smoothed += np.sum((out[interior - view.o0] - 1000.0) ** 2)
        raw += np.sum(noise[interior] ** 2)
    measured = np.sqrt(smoothed / raw)
    predicted = np.sqrt(np.mean([np.sum(paei_weights(view.x, view.y, view.m, i,
                                                     brute_members(view, i, a, False), a) ** 2)
                                 for i in interior]))
    print(f"PAEI noise reduction: measured {measured:.4f}, predicted {predicted:.4f}")
    assert measured == pytest.approx(predicted, rel=0.03)
    if linear:  # and not only statistically: the same numbers to round-off
        np.testing.assert_allclose(out[interior - view.o0], run_paei(view, a, False)[interior - view.o0],
                                   rtol=1e-13, atol=0)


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


def hydrostatic_start_pass(fit):
    """One pass of the solver's PAEI (density.paei_fit = fit) on the default
    hydrostatic start: the pressure change of each particle, the rows away
    from the side walls (no wall in their element) that are the top row and
    the inner ones, and rho0 g dx."""
    from physics_runs import case_config
    from psph.runner import set_up
    from psph.solver import correct_density, initialise

    cfg = case_config("hydrostatic", density={"paei_fit": fit})
    setup, dom, prm = set_up(cfg, Comm(MPI.COMM_SELF))
    assert prm.paei_half_width == pytest.approx(1.5 * cfg.numerics.dx)  # the case in point
    assert prm.paei_linear == (fit == "linear")
    o = initialise(dom, setup.particles, prm).owned
    before = o.rho.copy()
    correct_density(dom, o, prm)
    pressure = lambda rho: prm.b * ((rho / prm.rho0) ** prm.gamma - 1.0)
    dp = pressure(o.rho) - pressure(before)
    dx = cfg.numerics.dx
    away = (o.kind == 0) & (o.x > 4 * dx) & (o.x < cfg.tank.width - 4 * dx)
    top = away & (o.y > cfg.tank.water_depth - dx)
    inner = away & (o.y < cfg.tank.water_depth - 3 * dx) & (o.y > 4 * dx)
    assert top.sum() > 10 and inner.sum() > 100
    return dp, top, inner, cfg.fluid.rho0 * cfg.fluid.gravity * dx


def test_paei_free_surface_bias_on_the_hydrostatic_start():
    """At the free surface the element is half filled.  On a linear field
    the bilinear weights give the top row (half-width 1.5 dx: its members
    lie in the rows s = 0 and s = -2/3, all above s = -1 closed, none
    above): top nodes (3 rho_0 + rho_1)/4, bottom nodes (3 rho_0 + 5
    rho_1)/8, centre (9 rho_0 + 7 rho_1)/16, so the top row moves by 7/16
    of the one-row step rho_1 - rho_0: a pressure rise of 7/16 rho0 g dx.
    Interior rows, with members on both sides, keep a linear field."""
    dp, top, inner, rho0_g_dx = hydrostatic_start_pass("average")
    # to first order in the density step (the Tait EOS and the masses rho dx^2 are not linear)
    assert dp[top] == pytest.approx(7 / 16 * rho0_g_dx, rel=1e-3)
    assert np.abs(dp[inner]).max() < 1e-3 * rho0_g_dx


def test_linear_fit_on_the_hydrostatic_start_has_no_free_surface_bias():
    """The same pass with density.paei_fit = "linear": the start's density
    is linear in depth to first order, and the fitted plane's value at the
    particle is the particle's own, in the top row as inside.  The seed's
    bound for the inner rows (test above), now for the top row too (the fit
    meets the Tait EOS's curvature: ~0.1 Pa of the 0.25 Pa allowed)."""
    dp, top, inner, rho0_g_dx = hydrostatic_start_pass("linear")
    assert np.abs(dp[top]).max() < 1e-3 * rho0_g_dx
    assert np.abs(dp[inner]).max() < 1e-3 * rho0_g_dx


def linear_field(view):
    """A density varying by 1 % across the block in x and 2 % in y."""
    return 1000.0 * (1 + 0.01 * view.x / (30 * DX) - 0.02 * view.y / (20 * DX))


@pytest.mark.parametrize("boundary", [False, True])
def test_linear_fit_reproduces_a_linear_field(boundary):
    """Jittered lattice, masses varying by +-20 %, interior, free surfaces
    (top, right) and the wall corner: the fit returns each particle's own
    density to round-off (the 2 x 2 solve of differences d = rho_k - rho_i
    of ~10 kg/m3 at ~1e-16 relative: 1e-12 relative is far above it), while
    the seed's average is off at the free surfaces by a fraction of the
    field's change over the element (~1e-3 relative)."""
    rng = np.random.default_rng(5)
    parts = lattice_block(jitter=0.3, seed=5)
    owned, view = view_of(parts, 2 * H)
    view.m[:] *= 1 + rng.uniform(-0.2, 0.2, view.n)
    view.rho[:] = linear_field(view)
    fluid = np.nonzero(view.kind[view.o0:view.o1] == 0)[0] + view.o0
    fitted = run_paei(view, H, boundary, linear=True)
    np.testing.assert_allclose(fitted[fluid - view.o0], view.rho[fluid], rtol=1e-12, atol=0)
    seed = run_paei(view, H, boundary)
    assert np.max(np.abs(seed[fluid - view.o0] / view.rho[fluid] - 1)) > 1e-4  # else the test is void


def weighted_plane_at_particle(view, i, a, boundary, along_diagonal=False):
    """Reference for the linear fit, by numpy's least squares: the plane
    rho = c0 + c1 r + c2 s minimising sum_k w_k (plane(r_k, s_k) - rho_k)^2
    with the seed's weights w_k (paei_weights), evaluated at r = s = 0 (c0),
    before clipping; and the members' density range.  ``along_diagonal``:
    the line rho = c0 + c1 t instead, t = (r + s)/sqrt(2) (members on the
    diagonal through the particle)."""
    members = brute_members(view, i, a, boundary)
    w = paei_weights(view.x, view.y, view.m, i, members, a)
    r = (view.x[members] - view.x[i]) / a
    s = (view.y[members] - view.y[i]) / a
    rho = view.rho[members]
    sw = np.sqrt(w)
    columns = [np.ones_like(r), (r + s) / np.sqrt(2)] if along_diagonal else [np.ones_like(r), r, s]
    design = np.stack(columns, axis=1) * sw[:, None]
    coef = np.linalg.lstsq(design, (rho - view.rho[i]) * sw, rcond=None)[0]
    return view.rho[i] + coef[0], rho.min(), rho.max()


@pytest.mark.parametrize("boundary", [False, True])
def test_linear_fit_matches_least_squares_and_stays_in_range(boundary):
    """A linear field plus 1 % noise on a jittered block: each fluid
    particle's result is numpy's weighted least-squares plane at the
    particle, clipped to its members' [min, max].  Tolerance: both solve
    the same well-conditioned 3 x 3 problem (numpy by SVD) on differences
    of ~10 kg/m3: 1e-11 kg/m3 is a round-off bound.  (On this block no
    value needs the clip: the test below makes one that does.)"""
    rng = np.random.default_rng(6)
    parts = lattice_block(jitter=0.25, seed=6)
    owned, view = view_of(parts, 2 * H)
    view.rho[:] = linear_field(view) + rng.uniform(-10, 10, view.n)
    out = run_paei(view, H, boundary, linear=True)
    fluid = np.nonzero(view.kind[view.o0:view.o1] == 0)[0] + view.o0
    for i in fluid:
        plane, lo, hi = weighted_plane_at_particle(view, i, H, boundary)
        assert out[i - view.o0] == pytest.approx(min(max(plane, lo), hi), abs=1e-11)


@pytest.mark.parametrize("odd", [1010.0, 990.0])
def test_linear_fit_is_clipped_to_the_members_range(odd):
    """Four particles on a square, densities 1000, 1000, 1000 and odd (the
    last at the far corner from the first).  No plane goes through them
    (e.g. with equal weights it is 1000 + (odd - 1000)(r + s - 1/2)/2 per dx
    step, 1000 - (odd - 1000)/4 at the first corner): the first particle's
    fitted value lies beyond the members' range, below it for odd = 1010,
    above it for 990, and the result is the range's near end, 1000."""
    x = np.array([0.0, DX, 0.0, DX]) + 10 * DX
    y = np.array([0.0, 0.0, DX, DX]) + 10 * DX
    parts = Particles.from_arrays(x=x, y=y, rho=np.array([1000.0, 1000.0, 1000.0, odd]),
                                  m=np.full(4, 1000.0 * DX * DX), kind=np.zeros(4, np.int8),
                                  gid=np.arange(4, dtype=np.int64))
    owned, view = view_of(parts, 2 * H)
    out = run_paei(view, H, False, linear=True)
    first = int(np.nonzero(view.gid == 0)[0][0])
    plane, lo, hi = weighted_plane_at_particle(view, first, H, False)
    near_end = lo if odd > 1000 else hi
    assert abs(plane - near_end) > 1.0 and not lo <= plane <= hi  # out of range: not void
    assert out[first - view.o0] == near_end == 1000.0


def diagonal_rows(offsets, rho_of):
    """Rows of 12 particles along the diagonal y = x + 0.3 dx (a splash's
    filament), shifted across it by the given offsets [dx], density
    rho_of(x, y)."""
    t = (np.arange(12) + 0.5) * DX
    x = np.concatenate([t - o * DX / np.sqrt(2) for o in offsets])
    y = np.concatenate([t + 0.3 * DX + o * DX / np.sqrt(2) for o in offsets])
    n = x.size
    parts = Particles.from_arrays(x=x, y=y, rho=rho_of(x, y), m=np.full(n, 1000.0 * DX * DX),
                                  kind=np.zeros(n, np.int8), gid=np.arange(n, dtype=np.int64))
    return view_of(parts, 2 * H)[1]


def test_linear_fit_on_collinear_members_fits_their_line():
    """One diagonal row: the members' (r, s) are collinear, the plane's slope
    across the row is undetermined (its determinant is zero but for
    round-off: r and s come from different coordinates), and the fit is the
    weighted least-squares line along the row (numpy's, on t = distance
    along it; tolerance as in the plane's test), clipped; a density linear
    along the row is reproduced, which the seed's average is not."""
    view = diagonal_rows([0.0], lambda x, y: 1000.0 + 3.0 * ((x + y) / DX) ** 2)
    out = run_paei(view, H, False, linear=True)
    for i in range(view.o0, view.o1):
        line, lo, hi = weighted_plane_at_particle(view, i, H, False, along_diagonal=True)
        assert out[i - view.o0] == pytest.approx(min(max(line, lo), hi), abs=1e-11)
    view = diagonal_rows([0.0], lambda x, y: 1000.0 + 2.0 * (x + y) / DX)
    fitted, seed = run_paei(view, H, False, linear=True), run_paei(view, H, False)
    own = view.rho[view.o0:view.o1]
    np.testing.assert_allclose(fitted, own, rtol=1e-12, atol=0)
    assert np.max(np.abs(seed - own)) > 1.0  # the ends' average is off: not void


def test_linear_fit_on_a_thin_cloud_is_the_plane():
    """Two diagonal rows 0.01 dx apart: 1 - corr(r, s)^2 is ~1e-5, far above
    COLLINEAR, and a linear field is reproduced to round-off (its loss,
    eps/delta^2 relative, is ~1e-12 here: rtol 1e-10); a guard so strict
    that it took these members for a line would fit along it and miss the
    field's change across the rows."""
    view = diagonal_rows([0.0, 0.01], lambda x, y: 1000.0 * (1 + 0.3 * (x - 2 * y)))
    fitted = run_paei(view, H, False, linear=True)
    np.testing.assert_allclose(fitted, view.rho[view.o0:view.o1], rtol=1e-10, atol=0)
