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


@njit(cache=True)
def _element_cells(c, lo_edge, hi_edge, origin, inv_cs, n):
    """Cells [first, last] along one axis that the interval [lo_edge, hi_edge]
    meets, within the REACH cells either side of the particle's own cell c
    (the neighbour search's reach) and the lattice [0, n)."""
    first = int(math.floor((lo_edge - origin) * inv_cs - EDGE_MARGIN))
    last = int(math.floor((hi_edge - origin) * inv_cs + EDGE_MARGIN))
    return max(first, c - REACH, 0), min(last, c + REACH, n - 1)


@njit(cache=True)
def paei_density(x, y, rho, m, kind, cell, cell_start, ny, ncols, x0, y0, cs, o0, o1,
                 half_width, use_boundary, out):
    """PAEI corrected density of the fluid particles i in [o0, o1), written to
    out[i - o0] (other particles keep their rho).  Members k: |x_k - x_i| <= a
    and |y_k - y_i| <= a, fluid only unless ``use_boundary``.

    Only the cells that the element's square meets are scanned ((x0, y0):
    the corner of local cell 0, cs the cell size): with the default a = h
    and cells 2h wide that is 2 x 2 cells instead of 3 x 3.  The members and
    the order in which they are summed are those of the full scan, so the
    result is the same to the bit."""
    inv_a = 1.0 / half_width
    inv_cs = 1.0 / cs
    for i in range(o0, o1):
        if kind[i] != FLUID:
            out[i - o0] = rho[i]
            continue
        xi = x[i]
        yi = y[i]
        cx = cell[i] // ny
        cy = cell[i] - cx * ny
        c_first, c_last = _element_cells(cx, xi - half_width, xi + half_width, x0, inv_cs, ncols)
        r_first, r_last = _element_cells(cy, yi - half_width, yi + half_width, y0, inv_cs, ny)
        m1 = 0.0
        m2 = 0.0
        m3 = 0.0
        m4 = 0.0
        d1 = 0.0
        d2 = 0.0
        d3 = 0.0
        d4 = 0.0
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
                h1 = 0.25 * (1.0 - r) * (1.0 - s)
                h2 = 0.25 * (1.0 + r) * (1.0 - s)
                h3 = 0.25 * (1.0 + r) * (1.0 + s)
                h4 = 0.25 * (1.0 - r) * (1.0 + s)
                m1 += h1 * mk
                m2 += h2 * mk
                m3 += h3 * mk
                m4 += h4 * mk
                d1 += h1 * mr
                d2 += h2 * mr
                d3 += h3 * mr
                d4 += h4 * mr
        out[i - o0] = 0.25 * (d1 / m1 + d2 / m2 + d3 / m3 + d4 / m4)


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
