"""Analytical references of psph.exact: hydrostatic pressure and the static
equilibrium of a floating 2D rigid polygon.

Floating-body default case (tank water depth 1 m, so the waterline is y = 1.0
in the tank frame; body 0.8 L x 0.4 L with L = 1 m, mass 0.16 rho0 L^2, i.e.
half submerged, CG at the geometric centre shifted by e = 0.08 L to +x), as
computed by ``floating_equilibrium`` and checked against the wall-sided
formula in ``test_floating_body_default_case``:

    heel theta = -22.8074 deg   (clockwise: the side towards which the CG is
                                 shifted goes down)
    CG height  y_G = 0.968989 m  (tank frame; 0.031011 m below the waterline,
                                 y_G = 1 + e sin(theta) for this box)
    draft      0.339416 m        (lowest corner below the waterline)

Tolerances: the equilibrium is solved by false position down to rounding, so
quantities given in closed form are checked to 1e-12 (lengths are O(1 m)),
the wall-sided equation to 1e-9 m as asked (the observed residual is ~1e-16);
``gm`` is a central difference with step 1e-6 rad, so it is checked to 1e-7 m.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from psph.errors import ConfigError
from psph.exact import floating_equilibrium, heeled_state, hydrostatic_pressure

RHO0 = 1000.0


def box(width: float, height: float) -> np.ndarray:
    """Counter-clockwise box with its keel centre at the origin."""
    w = 0.5 * width
    return np.array([[-w, 0.0], [w, 0.0], [w, height], [-w, height]])


def wall_sided_theta(gm: float, bm: float, e: float) -> float:
    """Root of tan(t) (GM + BM tan(t)^2 / 2) = -e (the one real root when GM > 0)."""
    roots = np.roots([0.5 * bm, 0.0, gm, e])
    t = roots[np.abs(roots.imag) < 1e-12].real
    assert t.size == 1
    return math.atan(t[0])


def test_hydrostatic_pressure():
    assert hydrostatic_pressure(0.25, 1.0) == pytest.approx(1000.0 * 9.81 * 0.75, rel=1e-15)
    y = np.array([0.0, 0.5, 1.0, 1.2])
    np.testing.assert_allclose(hydrostatic_pressure(y, 1.0, rho0=1025.0, g=9.8),
                               1025.0 * 9.8 * (1.0 - y), rtol=1e-15)


@pytest.mark.parametrize("waterline", [None, 1.0])
@pytest.mark.parametrize("fill", [0.25, 0.5, 0.7])
def test_upright_box(waterline, fill):
    """Symmetric box, CG on the centre line: upright, draft = m / (rho0 B)."""
    b, d = 0.8, 0.4
    mass = fill * RHO0 * b * d
    kg = 0.5 * d
    r = floating_equilibrium(box(b, d), mass, [0.0, kg], rho0=RHO0, waterline=waterline)
    wl = 0.0 if waterline is None else waterline
    t = mass / (RHO0 * b)
    assert abs(r.theta) < 1e-12
    assert r.draft == pytest.approx(t, abs=1e-12)
    np.testing.assert_allclose(r.cg, [0.0, wl - t + kg], atol=1e-12)
    np.testing.assert_allclose(r.centre_of_buoyancy, [0.0, wl - 0.5 * t], atol=1e-12)
    assert r.displaced_area == pytest.approx(mass / RHO0, rel=1e-12)
    # metacentric height GM = KB + BM - KG, BM = I / A = B^3 / 12 / (B T)
    gm = 0.5 * t + b ** 2 / (12.0 * t) - kg
    assert r.gm == pytest.approx(gm, abs=1e-7)


@pytest.mark.parametrize("fill", [0.25, 0.5, 0.7])
def test_upright_wedge(fill):
    """A triangle floating apex down (width W at the top, height H, CG at its
    centroid): not wall-sided, its submerged area grows as the draft
    squared, A(d) = W d^2 / (2 H), so the water level is found by iteration
    (a box's linear area lands on the root in one step).  Closed form:
    d = H sqrt(fill), B 2d/3 above the apex, and GM = KB + BM - KG with the
    waterline width b = W d / H and BM = (b^3/12) / (b d/2) = b^2 / (6 d)."""
    w, height = 2.0, 0.5
    wedge = np.array([[0.0, 0.0], [0.5 * w, height], [-0.5 * w, height]])
    kg = 2.0 * height / 3.0
    mass = fill * RHO0 * 0.5 * w * height
    r = floating_equilibrium(wedge, mass, [0.0, kg], rho0=RHO0, waterline=1.0)
    d = height * math.sqrt(fill)
    b = w * d / height
    assert abs(r.theta) < 1e-12
    assert r.draft == pytest.approx(d, abs=1e-12)
    np.testing.assert_allclose(r.cg, [0.0, 1.0 - d + kg], atol=1e-12)
    np.testing.assert_allclose(r.centre_of_buoyancy, [0.0, 1.0 - d / 3.0], atol=1e-12)
    assert r.gm == pytest.approx(2.0 * d / 3.0 + b * b / (6.0 * d) - kg, abs=1e-7)


@pytest.mark.parametrize("e", [0.02, 0.04, 0.08, -0.08])
def test_wall_sided_box(e):
    """Box with the CG shifted by e from the centre line.

    Wall-sided formula (Biran & López-Pulido, Ship Hydrostatics and
    Stability, ch. 6): GZ = sin(t) (GM + BM tan^2(t) / 2) for the symmetric
    body; the shift adds -e cos(t) to the (restoring) arm of a
    counter-clockwise heel t, so at equilibrium
    tan(t) (GM + BM tan^2(t) / 2) = -e: a CG shifted to +x heels the body
    clockwise.  Valid while the waterline cuts both vertical sides.
    """
    b, d = 0.8, 0.4
    mass = 0.16 * RHO0  # half submerged: T = 0.2
    t_up, kg = 0.2, 0.2
    bm = b ** 2 / (12.0 * t_up)
    gm = 0.5 * t_up + bm - kg
    r = floating_equilibrium(box(b, d), mass, [e, kg], rho0=RHO0, waterline=1.0)
    tan = math.tan(r.theta)
    assert abs(tan * (gm + 0.5 * bm * tan ** 2) + e) < 1e-9
    assert r.theta == pytest.approx(wall_sided_theta(gm, bm, e), abs=1e-12)
    assert math.copysign(1.0, r.theta) == -math.copysign(1.0, e)
    # validity: deck edge dry and bottom corner wet (two vertices each side)
    below = r.polygon[:, 1] < 1.0
    assert below.sum() == 2 and below[:2].all()  # keel corners are vertices 0, 1
    # wall-sided: the waterline pivots about the centre line point at height T
    y_g = 1.0 + e * math.sin(r.theta) + (kg - t_up) * math.cos(r.theta)
    np.testing.assert_allclose(r.cg, [e, y_g], atol=1e-12)
    assert r.centre_of_buoyancy[0] == pytest.approx(e, abs=1e-12)
    assert r.displaced_area == pytest.approx(0.16, rel=1e-12)
    assert r.gm > 0.0


def test_floating_body_default_case():
    """The seed case anywhere in the tank frame equals the wall-sided
    solution (test_wall_sided_box), and rounds to the figures the README
    quotes (heel -22.807 degrees, CG height 0.96899 L)."""
    L, e, b, t_up, kg = 1.0, 0.08, 0.8, 0.2, 0.2
    body = box(b * L, 0.4 * L) + [0.5, 0.8]  # anywhere in the tank frame
    cg = np.array([0.5 + e * L, 0.8 + kg * L])
    r = floating_equilibrium(body, 0.16 * RHO0 * L ** 2, cg, rho0=RHO0, waterline=1.0)
    bm = b ** 2 / (12.0 * t_up)
    theta = wall_sided_theta(0.5 * t_up + bm - kg, bm, e)
    assert r.theta == pytest.approx(theta, abs=1e-12)
    assert r.cg[0] == cg[0]
    assert r.cg[1] == pytest.approx(1.0 + e * L * math.sin(r.theta), abs=1e-12)
    # the deepest keel corner: T cos(t) below the pivot on the centre line,
    # plus half the beam times |sin(t)|
    assert r.draft == pytest.approx(t_up * math.cos(theta) + 0.5 * b * abs(math.sin(theta)), abs=1e-12)
    assert (f"{math.degrees(r.theta):.3f}", f"{r.cg[1]:.5f}") == ("-22.807", "0.96899")


def test_square_in_other_frames():
    """Same square and CG described differently: same world equilibrium."""
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    cg = np.array([0.6, 0.45])
    mass = 0.3 * RHO0
    ref = floating_equilibrium(sq, mass, cg)
    assert abs(ref.arm) < 1e-12 and ref.gm > 0.0
    # other start vertex, and clockwise order
    for poly in (np.roll(sq, 2, axis=0), sq[::-1]):
        r = floating_equilibrium(poly, mass, cg)
        assert r.theta == pytest.approx(ref.theta, abs=1e-12)
        assert r.draft == pytest.approx(ref.draft, abs=1e-12)
        np.testing.assert_allclose(r.cg, ref.cg, atol=1e-12)
    # body frame rotated by +90 deg (vertices and CG): heel is 90 deg less
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])
    r = floating_equilibrium(sq @ rot.T, mass, rot @ cg, theta0=-0.5 * math.pi)
    assert r.theta == pytest.approx(ref.theta - 0.5 * math.pi, abs=1e-12)
    assert r.draft == pytest.approx(ref.draft, abs=1e-12)
    assert r.cg[1] == pytest.approx(ref.cg[1], abs=1e-12)
    shift = np.array([r.cg[0] - ref.cg[0], 0.0])  # x of G is kept from the input
    np.testing.assert_allclose(r.polygon - shift, ref.polygon, atol=1e-12)
    # translated body frame: same heel and draft, x of G follows
    r = floating_equilibrium(sq + [5.0, 3.0], mass, cg + [5.0, 3.0])
    assert r.theta == pytest.approx(ref.theta, abs=1e-12)
    np.testing.assert_allclose(r.cg, ref.cg + [5.0, 0.0], atol=1e-12)


def potential(state) -> float:
    """Potential energy per unit weight, up to a constant: y_G - y_B (the
    displaced area is fixed)."""
    return float(state.cg[1] - state.centre_of_buoyancy[1])


def test_tall_box_unstable_upright():
    """Tall narrow box, high CG: upright is an unstable equilibrium; the
    function must return a heeled stable one."""
    b, d, kg = 0.2, 1.0, 0.7
    mass = 0.5 * RHO0 * b * d
    poly, cg = box(b, d), [0.0, kg]
    t = 0.5 * d
    assert 0.5 * t + b ** 2 / (12.0 * t) - kg < 0.0  # GM < 0 upright
    delta = 1e-3
    for s in (1.0, -1.0):  # upright: the buoyancy moment increases the heel
        assert s * heeled_state(poly, mass, cg, s * delta).arm > 0.0
    r = floating_equilibrium(poly, mass, cg, theta0=0.1)
    assert r.theta > 0.1 and abs(r.arm) < 1e-12 and r.gm > 0.0
    for s in (1.0, -1.0):  # restoring moment about the equilibrium
        h = heeled_state(poly, mass, cg, r.theta + s * delta)
        assert s * h.arm < 0.0
        assert potential(h) > potential(r)  # energy minimum
    # symmetric body: starting on the other side gives the mirror image
    m = floating_equilibrium(poly, mass, cg, theta0=-0.1)
    assert m.theta == pytest.approx(-r.theta, abs=1e-12)
    assert m.draft == pytest.approx(r.draft, abs=1e-12)


def test_concave_catamaran():
    """Two hulls joined by a deck (concave polygon), upright: draft from
    Archimedes, GM = KB + I/A - KG with the split waterplane's inertia."""
    cat = np.array([[-1.0, 0.0], [-0.6, 0.0], [-0.6, 0.3], [0.6, 0.3], [0.6, 0.0],
                    [1.0, 0.0], [1.0, 0.5], [-1.0, 0.5]])
    mass, kg = 0.16 * RHO0, 0.25  # T = 0.16 / (2 * 0.4) = 0.2, under the deck
    r = floating_equilibrium(cat, mass, [0.0, kg])
    t = 0.2
    assert abs(r.theta) < 1e-12
    assert r.draft == pytest.approx(t, abs=1e-12)
    inertia = 2.0 * (0.4 ** 3 / 12.0 + 0.4 * 0.8 ** 2)
    assert r.gm == pytest.approx(0.5 * t + inertia / (2 * 0.4 * t) - kg, abs=1e-7)


SQ = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


@pytest.mark.parametrize("polygon, mass, cg, match", [
    (SQ, 0.0, [0.5, 0.5], "mass must be > 0"),
    (SQ, -1.0, [0.5, 0.5], "mass must be > 0"),
    (SQ, 1001.0, [0.5, 0.5], "does not float"),
    (SQ, 1000.0, [0.5, 0.5], "does not float"),
    (np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), 1.0, [1.0, 1.0], "degenerate"),
    (SQ[:2], 1.0, [0.5, 0.5], "n >= 3"),
    (SQ, 1.0, [0.5, 0.5, 0.0], "shape"),
    (np.where(SQ == 1.0, np.nan, SQ), 1.0, [0.5, 0.5], "finite"),
])
def test_bad_input(polygon, mass, cg, match):
    with pytest.raises(ConfigError, match=match):
        floating_equilibrium(polygon, mass, cg)
    with pytest.raises(ConfigError, match=match):
        heeled_state(polygon, mass, cg, 0.0)


def test_bad_density():
    with pytest.raises(ConfigError, match="rho0"):
        floating_equilibrium(SQ, 100.0, [0.5, 0.5], rho0=0.0)


SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])  # G at (0.6, 0.45): heels


def test_the_branch_nearest_theta0_is_found_a_turn_on():
    """theta is in [theta0 - pi, theta0 + pi]: one turn on, the same
    equilibrium plus 2 pi."""
    ref = floating_equilibrium(SQUARE, 300.0, [0.6, 0.45])
    turned = floating_equilibrium(SQUARE, 300.0, [0.6, 0.45], theta0=2 * math.pi)
    assert turned.theta == pytest.approx(ref.theta + 2 * math.pi, abs=1e-12)


def test_heeled_state_takes_the_waterline():
    """A waterline at y = 1 lifts the floating state by 1, nothing else."""
    at_0 = heeled_state(SQUARE, 300.0, [0.6, 0.45], 0.3)
    at_1 = heeled_state(SQUARE, 300.0, [0.6, 0.45], 0.3, waterline=1.0)
    np.testing.assert_allclose(at_1.cg, at_0.cg + [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(at_1.polygon, at_0.polygon + [0.0, 1.0], atol=1e-12)
    assert at_1.draft == pytest.approx(at_0.draft, abs=1e-12)
