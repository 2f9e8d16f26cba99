"""Density corrections (DESIGN section 4), selected by ``density.correction``:

- ``paei``: particle-attached element interpolation (Seo, Park, Kim & Lee,
  Adv. Eng. Softw. 154 (2021) 102972, eqs. 7-10 of the seed).  Each fluid
  particle i carries an axis-aligned square element of half-width a,
  centred on x_i, with bilinear shape functions on local coordinates
  (r, s) = (x_k - x_i, y_k - y_i)/a in [-1, 1]^2:
      H_1 = (1-r)(1-s)/4, H_2 = (1+r)(1-s)/4, H_3 = (1+r)(1+s)/4, H_4 = (1-r)(1+s)/4.
  Over the particles k inside the element (i included):
      M_j = sum_k H_j(r_k, s_k) m_k,
      D_j = (1/M_j) sum_k H_j(r_k, s_k) m_k rho_k          (nodal densities)
  and the corrected density is the element field at its centre,
      rho_i <- sum_j H_j(0, 0) D_j = (D_1 + D_2 + D_3 + D_4)/4.
  The result is a convex combination of the rho_k, with weights
  w_k = m_k/4 sum_j H_j(k)/M_j >= 0 summing to 1; M_j >= m_i/4 > 0 because
  i sits at the centre, so it is defined next to a free surface too.
  ``density.paei_fit = "linear"`` (psph's extension, not the seed's) takes
  instead the value at x_i of the plane fitted through the members by
  least squares with those weights w_k: a linear density field is then
  reproduced next to a free surface too, where the seed's centre value is
  biased (docs/long_runs.md).
- ``shepard``: zeroth-order kernel re-initialisation (e.g. Colagrossi &
  Landrini 2003, eq. 22): rho_i <- sum_k m_k W_ik / sum_k (m_k/rho_k) W_ik.
- ``delta``: density diffusion in the continuity equation (Molteni &
  Colagrossi 2009, eq. 12; in psph.physics.fluid), not a re-initialisation.
- ``none``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from psph.physics.fluid import FLUID
from psph.physics.kernels import kernel_w
from psph.physics.neighbours import REACH, column_range

CORRECTIONS = ("none", "paei", "shepard", "delta")
REINITIALISING = ("paei", "shepard")  # the ones applied every `density.every` steps


# Cells scanned for an element are those its square meets, widened by this
# fraction of a cell so that floating-point rounding can never drop a member
# that lies on the square's edge (an extra cell only costs rejected candidates).
EDGE_MARGIN = 1e-6

# Node j's corner (+-1, +-1) in the element's (r, s): H_j = (1 + R_j r)(1 + S_j s)/4
_SIGN_R = np.array([-1.0, 1.0, 1.0, -1.0])
_SIGN_S = np.array([-1.0, -1.0, 1.0, 1.0])


@njit(cache=True)
def _element_cells(c, lo_edge, hi_edge, origin, inv_cs, n):
    """Cells [first, last] along one axis that the interval [lo_edge, hi_edge]
    meets, within the REACH cells either side of the particle's own cell c
    (the neighbour search's reach) and the lattice [0, n)."""
    first = int(math.floor((lo_edge - origin) * inv_cs - EDGE_MARGIN))
    last = int(math.floor((hi_edge - origin) * inv_cs + EDGE_MARGIN))
    return max(first, c - REACH, 0), min(last, c + REACH, n - 1)


# Columns of the per-node sums S[j, q] = sum_k H_j(r_k, s_k) m_k f_q(k) over an
# element's members k, with f_q = 1, rho_k, r, s, r^2, r s, s^2, d, r d, s d
# (d = rho_k - rho_i); "average" needs only the first two.
_MASS, _MASS_RHO, _R, _S, _RR, _RS, _SS, _D, _RD, _SD = range(10)
N_NODE_SUMS = 10

# The linear fit's 2 x 2 normal matrix C (the members' weighted covariance of
# (r, s)) is singular when the members lie on a line (two members; a
# filament).  det C / (C_rr C_ss) = 1 - corr(r, s)^2 is computed with an
# error of a few eps (relative to C_rr C_ss), so below COLLINEAR the members
# are taken as lying on a line and fitted along it; above it the plane's
# slopes carry at least ~8 correct digits.  (In exact arithmetic the fitted
# value does not change under affine maps of (r, s), so a cloud that is
# thin along an axis is as well conditioned as a round one; a thin cloud
# across the axes, of width delta, loses digits as eps/delta^2, which this
# bound limits.)
COLLINEAR = 1e-8


@njit(cache=True)
def _element_sums(x, y, rho, m, kind, cell_start, ny, i, c_first, c_last, r_first, r_last,
                  inv_a, use_boundary, linear, sums):
    """Fill sums[j, q] (see N_NODE_SUMS) over the members of particle i's
    element in the given cell ranges; returns the members' least and
    greatest d = rho_k - rho_i.  Only the first two columns, and (0, 0),
    unless linear."""
    sums[:, :] = 0.0
    d_lo = 0.0  # i is a member of its own element: d = 0 is among them
    d_hi = 0.0
    xi = x[i]
    yi = y[i]
    for cc in range(c_first, c_last + 1):
        for k in range(cell_start[cc * ny + r_first], cell_start[cc * ny + r_last + 1]):
            if kind[k] != FLUID and not use_boundary:
                continue
            r = (x[k] - xi) * inv_a
            s = (y[k] - yi) * inv_a
            if r < -1.0 or r > 1.0 or s < -1.0 or s > 1.0:
                continue
            mk = m[k]
            mr = mk * rho[k]
            d = 0.0
            if linear:  # the average needs neither d nor its range
                d = rho[k] - rho[i]
                d_lo = min(d_lo, d)
                d_hi = max(d_hi, d)
            for j in range(4):
                # bilinear shape functions of the seed's element (eq. 7)
                hj = 0.25 * (1.0 + _SIGN_R[j] * r) * (1.0 + _SIGN_S[j] * s)
                sums[j, _MASS] += hj * mk
                sums[j, _MASS_RHO] += hj * mr
                if linear:
                    hm = hj * mk
                    sums[j, _R] += hm * r
                    sums[j, _S] += hm * s
                    sums[j, _RR] += hm * r * r
                    sums[j, _RS] += hm * r * s
                    sums[j, _SS] += hm * s * s
                    sums[j, _D] += hm * d
                    sums[j, _RD] += hm * r * d
                    sums[j, _SD] += hm * s * d
    return d_lo, d_hi


@njit(cache=True)
def _element_average(sums):
    """The seed's corrected density (eqs. 8-10): nodal densities
    D_j = sum_k H_j m_k rho_k / sum_k H_j m_k, centre value (D_1+D_2+D_3+D_4)/4."""
    return 0.25 * (sums[0, _MASS_RHO] / sums[0, _MASS] + sums[1, _MASS_RHO] / sums[1, _MASS]
                   + sums[2, _MASS_RHO] / sums[2, _MASS] + sums[3, _MASS_RHO] / sums[3, _MASS])


@njit(cache=True)
def _weighted_moment(sums, q):
    """sum_k w_k f_q(k) with the seed's convex weights
    w_k = m_k/4 sum_j H_j(k)/M_j (so that the average is sum_k w_k rho_k)."""
    return 0.25 * (sums[0, q] / sums[0, _MASS] + sums[1, q] / sums[1, _MASS]
                   + sums[2, q] / sums[2, _MASS] + sums[3, q] / sums[3, _MASS])


@njit(cache=True)
def _fit_offset(r_bar, s_bar, d_bar, c_rr, c_rs, c_ss, c_rd, c_sd):
    """d = rho - rho_i at the particle (r = s = 0) of the weighted
    least-squares fit through the members (moments: _linear_fit_at_particle):
    the plane when the members span the plane; else the line they lie on,
    which passes through the particle (one of them), with direction u (a
    row of the rank-one C) and coordinate t = u.(r, s):
        d = d_bar + beta (t - t_bar),  beta = C_td / C_tt,
    C_tt = u^T C u, C_td = u.(C_rd, C_sd); else (i alone) d_bar."""
    det = c_rr * c_ss - c_rs * c_rs
    if c_rr > 0.0 and c_ss > 0.0 and det > COLLINEAR * c_rr * c_ss:
        b = (c_ss * c_rd - c_rs * c_sd) / det
        c = (c_rr * c_sd - c_rs * c_rd) / det
        return d_bar - b * r_bar - c * s_bar
    ur, us = (c_rr, c_rs) if c_rr >= c_ss else (c_rs, c_ss)
    norm = math.sqrt(ur * ur + us * us)
    if norm == 0.0:
        return d_bar
    ur /= norm
    us /= norm
    c_tt = ur * ur * c_rr + 2.0 * ur * us * c_rs + us * us * c_ss
    if c_tt <= 0.0:
        return d_bar
    return d_bar - (ur * c_rd + us * c_sd) / c_tt * (ur * r_bar + us * s_bar)


@njit(cache=True)
def _linear_fit_at_particle(sums, rho_i, d_lo, d_hi):
    """psph's linear variant: the value at the particle (r = s = 0) of the
    least-squares plane rho = rho_i + d_bar + b (r - r_bar) + c (s - s_bar)
    through the members, weighted by the seed's w_k:
        [C_rr C_rs; C_rs C_ss] (b, c) = (C_rd, C_sd),
        C_uv = sum_k w_k (u_k - u_bar)(v_k - v_bar),  u_bar = sum_k w_k u_k,
        rho_i <- rho_i + d_bar - b r_bar - c s_bar.
    A linear density field is reproduced exactly wherever the members span
    the plane (next to a free surface, where the seed's average is biased);
    where the weighted first moments vanish (r_bar = s_bar = 0) it is the
    seed's average.  Members on a line (COLLINEAR) are fitted along it
    (_fit_offset).  The result is clipped to the members' [min, max], which
    a linear field's rho_i is in."""
    r_bar = _weighted_moment(sums, _R)
    s_bar = _weighted_moment(sums, _S)
    d_bar = _weighted_moment(sums, _D)
    value = _fit_offset(r_bar, s_bar, d_bar,
                        _weighted_moment(sums, _RR) - r_bar * r_bar,
                        _weighted_moment(sums, _RS) - r_bar * s_bar,
                        _weighted_moment(sums, _SS) - s_bar * s_bar,
                        _weighted_moment(sums, _RD) - r_bar * d_bar,
                        _weighted_moment(sums, _SD) - s_bar * d_bar)
    return rho_i + min(max(value, d_lo), d_hi)


@njit(cache=True)
def paei_density(x, y, rho, m, kind, cell, cell_start, ny, ncols, x0, y0, cs, o0, o1,
                 half_width, use_boundary, linear, out):
    """PAEI corrected density of the fluid particles i in [o0, o1), written to
    out[i - o0] (other particles keep their rho).  Members k: |x_k - x_i| <= a
    and |y_k - y_i| <= a, fluid only unless ``use_boundary``.  ``linear``
    selects psph's linear fit (_linear_fit_at_particle) over the seed's
    element average.

    Only the cells that the element's square meets are scanned ((x0, y0):
    the corner of local cell 0, cs the cell size): with the default a = h
    and cells 2h wide that is 2 x 2 cells instead of 3 x 3.  The members and
    the order in which they are summed are those of the full scan, so the
    result is the same to the bit."""
    inv_a = 1.0 / half_width
    inv_cs = 1.0 / cs
    sums = np.empty((4, N_NODE_SUMS))
    for i in range(o0, o1):
        if kind[i] != FLUID:
            out[i - o0] = rho[i]
            continue
        cx = cell[i] // ny
        cy = cell[i] - cx * ny
        c_first, c_last = _element_cells(cx, x[i] - half_width, x[i] + half_width, x0, inv_cs, ncols)
        r_first, r_last = _element_cells(cy, y[i] - half_width, y[i] + half_width, y0, inv_cs, ny)
        d_lo, d_hi = _element_sums(x, y, rho, m, kind, cell_start, ny, i, c_first, c_last,
                                   r_first, r_last, inv_a, use_boundary, linear, sums)
        if linear:
            out[i - o0] = _linear_fit_at_particle(sums, rho[i], d_lo, d_hi)
        else:
            out[i - o0] = _element_average(sums)


@njit(cache=True)
def paei_weights(x, y, m, i, members, half_width):
    """The convex weights w_k of the PAEI result rho_i = sum_k w_k rho_k for
    the given member indices (a reference evaluation for tests and the
    noise-reduction estimate)."""
    n = members.size
    h = np.zeros((n, 4))
    mj = np.zeros(4)
    for t in range(n):
        k = members[t]
        r = (x[k] - x[i]) / half_width
        s = (y[k] - y[i]) / half_width
        h[t, 0] = 0.25 * (1.0 - r) * (1.0 - s)
        h[t, 1] = 0.25 * (1.0 + r) * (1.0 - s)
        h[t, 2] = 0.25 * (1.0 + r) * (1.0 + s)
        h[t, 3] = 0.25 * (1.0 - r) * (1.0 + s)
        for j in range(4):
            mj[j] += h[t, j] * m[k]
    w = np.zeros(n)
    for t in range(n):
        for j in range(4):
            w[t] += 0.25 * h[t, j] * m[members[t]] / mj[j]
    return w


@njit(cache=True)
def shepard_density(x, y, rho, m, kind, cell, cell_start, ny, ncols, o0, o1,
                    h, kernel, out):
    """Shepard-filtered density of the fluid particles in [o0, o1) (fluid
    neighbours, i included), written to out[i - o0]."""
    support2 = 4.0 * h * h
    for i in range(o0, o1):
        if kind[i] != FLUID:
            out[i - o0] = rho[i]
            continue
        xi = x[i]
        yi = y[i]
        cx = cell[i] // ny
        cy = cell[i] - cx * ny
        num = 0.0
        den = 0.0
        for cc in range(max(cx - REACH, 0), min(cx + REACH, ncols - 1) + 1):
            lo, hi = column_range(cell_start, ny, cc, cy)
            for k in range(lo, hi):
                if kind[k] != FLUID:
                    continue
                dx = xi - x[k]
                dy = yi - y[k]
                r2 = dx * dx + dy * dy
                if r2 >= support2:
                    continue
                w = kernel_w(math.sqrt(r2), h, kernel)
                num += m[k] * w
                den += m[k] / rho[k] * w
        out[i - o0] = num / den
