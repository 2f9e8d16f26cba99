"""Smoothing kernels: normalisation, derivative and pair antisymmetry."""
import math

import numpy as np
import pytest

from psph.physics.kernels import (CUBIC_SPLINE, WENDLAND_C2, kernel_dwdr_over_r_array,
                                  kernel_w_array)

KERNELS = [WENDLAND_C2, CUBIC_SPLINE]


def radial_integral(fn, h, kernel):
    """int_0^{2h} f(r) 2 pi r dr by Gauss-Legendre on [0,h] and [h,2h]: the
    kernels are polynomials on each piece (degree <= 6 with the factor r),
    so 10 nodes integrate them exactly up to round-off."""
    nodes, weights = np.polynomial.legendre.leggauss(10)
    total = 0.0
    for a, b in ((0.0, h), (h, 2 * h)):
        r = 0.5 * (b - a) * nodes + 0.5 * (a + b)
        total += 0.5 * (b - a) * np.sum(weights * fn(r, h, kernel) * 2 * math.pi * r)
    return total


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("h", [0.013, 1.0, 7.5])
def test_kernel_normalised_to_round_off(kernel, h):
    assert radial_integral(kernel_w_array, h, kernel) == pytest.approx(1.0, abs=1e-13)


@pytest.mark.parametrize("kernel", KERNELS)
def test_kernel_vanishes_outside_support(kernel):
    r = np.array([2.0, 2.0 + 1e-12, 3.0, 100.0])
    assert np.all(kernel_w_array(r, 1.0, kernel) == 0.0)
    assert np.all(kernel_dwdr_over_r_array(r, 1.0, kernel) == 0.0)


@pytest.mark.parametrize("kernel", KERNELS)
def test_derivative_matches_finite_difference(kernel):
    h = 0.7
    r = np.linspace(0.05, 1.95, 39) * h
    eps = 1e-6 * h
    fd = (kernel_w_array(r + eps, h, kernel) - kernel_w_array(r - eps, h, kernel)) / (2 * eps)
    analytic = kernel_dwdr_over_r_array(r, h, kernel) * r
    np.testing.assert_allclose(analytic, fd, rtol=1e-6, atol=1e-9 / h**3)


@pytest.mark.parametrize("kernel", KERNELS)
def test_interior_lattice_gradient_sums_to_zero(kernel):
    """In the interior of a regular lattice sum_j grad_i W_ij = 0 by symmetry
    (the pair gradients are antisymmetric, grad_i W_ij = -grad_j W_ij).  Any
    radial profile passes this; the profile itself is tested by the first
    moment below."""
    h = 1.5
    g = np.arange(-5, 6, dtype=float)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    r = np.hypot(x, y)
    keep = r > 0
    f = kernel_dwdr_over_r_array(r[keep], h, kernel)
    gx = np.sum(f * (0 - x[keep]))
    gy = np.sum(f * (0 - y[keep]))
    scale = np.sum(np.abs(f * x[keep]))
    assert abs(gx) <= 1e-14 * scale and abs(gy) <= 1e-14 * scale


def first_moment(h, kernel, dx=1.0):
    """M = sum_j V_j (x_j - x_i) (x) grad_i W_ij at a node x_i = 0 of an
    infinite square lattice of spacing dx (V_j = dx^2; the lattice is cut at
    the support 2h, beyond which every term is zero)."""
    n = int(np.ceil(2 * h / dx)) + 1
    g = np.arange(-n, n + 1) * dx
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    f = kernel_dwdr_over_r_array(np.hypot(x, y), h, kernel)
    gradx, grady = (0 - x) * f, (0 - y) * f  # grad_i W_ij = (x_i - x_j) (1/r) dW/dr
    return dx * dx * np.array([[np.sum(x * gradx), np.sum(x * grady)],
                               [np.sum(y * gradx), np.sum(y * grady)]])


@pytest.mark.parametrize("kernel", KERNELS)
def test_continuum_first_moment_is_the_identity_to_round_off(kernel):
    """int (x' - x) (x) grad_x W(x - x') dx' = I (integrate by parts with the
    normalisation int W = 1).  For a radial kernel its trace is
    -int r^2 (1/r dW/dr) 2 pi r dr = 2 int W 2 pi r dr = 2; the integrand is
    a polynomial on [0, h] and [h, 2h] for both kernels (the cubic's 1/q
    cancels against r^3), so Gauss-Legendre gives it to round-off.  This
    ties kernel_dwdr_over_r to kernel_w's normalisation: a wrong radial
    profile (a wrong power of t, a wrong constant) changes the moment by O(1)."""
    h = 0.37
    trace = radial_integral(lambda r, hh, k: -r * r * kernel_dwdr_over_r_array(r, hh, k), h, kernel)
    assert trace == pytest.approx(2.0, abs=1e-13)


@pytest.mark.parametrize("kernel", KERNELS)
def test_interior_lattice_first_moment_is_the_identity(kernel):
    """The discrete first moment sum_j V_j (x_j - x_i) (x) grad_i W_ij on an
    interior regular lattice is +I up to the lattice quadrature error.  (The
    sign: with grad_i W_ij = (x_i - x_j) W'/r and W' < 0 the diagonal terms
    are positive; it is the SPH gradient of f(x) = x, so it must be +I.)

    Bound: the lattice sum is the trapezoidal rule for the continuum moment
    (= I exactly, test above); by Poisson summation its error is the sum of
    the integrand's Fourier transform at the non-zero reciprocal lattice
    vectors 2 pi k/dx.  For these C2 kernels that transform falls off at
    least as (dx/h)^4, so the error is small at h = 1.5 dx and shrinks as
    h/dx grows.  Measured deficit max |M - I| at h = 1.5 dx: 2.6e-3
    (Wendland C2), 6.7e-3 (cubic spline); the aliasing error oscillates
    with h/dx, so the bound 1e-2 is set above both.  The wrong-profile
    errors this must catch are O(1) (e.g. Wendland's t^3 -> t^2 gives
    M = 7/3 I), far outside it.  Doubling h/dx to 3 must cut the deficit by
    at least 8, i.e. at least third order (the (dx/h)^4 estimate gives 16;
    measured 28 and 46).  Off-diagonal terms vanish and M_xx = M_yy by the
    lattice's mirror and 90-degree symmetry, to round-off."""
    deficit = {}
    for h_over_dx in (1.5, 3.0):
        dx = 0.01
        m = first_moment(h_over_dx * dx, kernel, dx)
        # each sum has ~(4h/dx)^2 terms of size <= ~1/(h/dx)^2: round-off ~ 1e-15
        assert abs(m[0, 1]) <= 1e-14 and abs(m[1, 0]) <= 1e-14
        assert abs(m[0, 0] - m[1, 1]) <= 1e-14
        deficit[h_over_dx] = np.max(np.abs(m - np.eye(2)))
    print(f"first-moment deficit, kernel {kernel}: {deficit}")
    assert deficit[1.5] <= 1e-2
    assert deficit[3.0] <= deficit[1.5] / 8
