"""Global cell lattice, cell lists and the canonical particle order.

The lattice is one for the whole domain, whatever the number of ranks: cells
of size ``cs`` (the largest interaction radius / REACH) from the corner
``(x0, y0)``, ``nx`` columns by ``ny`` rows.  A particle's cell is
``(ix, iy) = floor((x - x0)/cs), floor((y - y0)/cs)`` and its linear index is
x-major, ``ix * ny + iy``, so that a strip of columns is a contiguous range
of cells and the cells (ix, iy-REACH..iy+REACH) of a column are contiguous in
memory.

The *canonical order* sorts particles by (cell, gid).  Every neighbour pass
visits, for particle i, the cells of columns ix-REACH..ix+REACH in this order, so the
floating-point sum of any SPH quantity is formed in the same order on any
number of ranks: this is what makes results bit-identical across rank counts
(DESIGN section 6).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


REACH = 1
"""Columns per interaction radius: a lattice column is radius / REACH wide,
and a pass looks at the 2 REACH + 1 columns around a particle.  REACH = 2
(with square cells) scanned 6.25 r^2 of area instead of 9 r^2, but its
shorter, more numerous candidate ranges measured slower (cell-list count
pass on 23,618 particles: 4.1-4.6 ms against 2.7-3.2 ms with REACH = 1)."""


@dataclass(frozen=True)
class Lattice:
    """The global cell lattice (same on every rank)."""

    x0: float
    y0: float
    cs: float
    nx: int
    ny: int

    @classmethod
    def covering(cls, xmin: float, xmax: float, ymin: float, ymax: float, cs: float) -> "Lattice":
        """Smallest lattice of cell size ``cs`` with corner (xmin, ymin) covering the box."""
        nx = max(1, math.ceil((xmax - xmin) / cs))
        ny = max(1, math.ceil((ymax - ymin) / cs))
        return cls(float(xmin), float(ymin), float(cs), int(nx), int(ny))

    @property
    def xmax(self) -> float:
        return self.x0 + self.nx * self.cs

    @property
    def ymax(self) -> float:
        return self.y0 + self.ny * self.cs


@njit(cache=True, inline="always")
def column_range(cell_start, ny, cc, cy):
    """Index range [lo, hi) of the particles in column cc, rows cy-REACH..cy+REACH
    (contiguous in the canonical order), clipped to the lattice."""
    return (cell_start[cc * ny + max(cy - REACH, 0)],
            cell_start[cc * ny + min(cy + REACH, ny - 1) + 1])


@njit(cache=True)
def cell_columns_rows(x, y, x0, y0, cs, nx, ny, ix, iy):
    """Fill the cell column/row of each particle; return the index of the
    first particle outside the lattice, or -1 if all are inside."""
    first_out = -1
    inv = 1.0 / cs
    for k in range(x.size):
        fx = math.floor((x[k] - x0) * inv)
        fy = math.floor((y[k] - y0) * inv)
        if not (fx >= 0 and fx < nx and fy >= 0 and fy < ny):  # also catches NaN
            if first_out < 0:
                first_out = k
            fx = 0
            fy = 0
        ix[k] = fx
        iy[k] = fy
    return first_out


@njit(cache=True)
def strip_moves(ix, cuts, rank):
    """Where the particles of strip ``rank`` go: rank r owns the lattice
    columns [cuts[r], cuts[r+1]), ix are the particles' columns (all inside
    the lattice).  One pass instead of numpy's searchsorted, comparison and
    nonzero.  Returns (stay, leaving, dest, first_far): stay[k] is True for
    the particles whose column is still the rank's, leaving the indices of
    the others in ascending order, dest their new owners, first_far the
    first of them whose owner is not rank +- 1 (-1 if none)."""
    n = ix.size
    stay = np.empty(n, np.bool_)
    leaving = np.empty(n, np.int64)
    dest = np.empty(n, np.int64)
    lo = cuts[rank]
    hi = cuts[rank + 1]
    k = 0
    first_far = -1
    for i in range(n):
        c = ix[i]
        if c >= lo and c < hi:
            stay[i] = True
            continue
        stay[i] = False
        r = rank
        while c < cuts[r]:
            r -= 1
        while c >= cuts[r + 1]:
            r += 1
        if first_far < 0 and (r < rank - 1 or r > rank + 1):
            first_far = i
        leaving[k] = i
        dest[k] = r
        k += 1
    return stay, leaving[:k], dest[:k], first_far


@njit(cache=True)
def canonical_permutation(cell, gid, n_cells):
    """Permutation sorting by (cell, gid): union_permutation of all the
    rows with nothing added (cells as lattice columns of one row each).
    Returns (perm, cell_start) where the particles of cell c are
    perm[cell_start[c]:cell_start[c+1]]."""
    n = cell.size
    perm, sorted_cells = union_permutation(cell, np.zeros(n, np.int64), np.ones(n, np.bool_),
                                           gid, cell[:0], cell[:0], gid[:0], 0, 1, n_cells)
    return perm, cell_start_of_sorted(sorted_cells, n_cells)


@njit(cache=True)
def union_permutation(ix, iy, keep, gid, aix, aiy, agid, col0, ny, n_cells):
    """Canonical (cell, gid) order of the union of the rows k of ``a`` with
    ``keep[k]`` and all rows of ``b`` (lattice columns/rows ix, iy and aix,
    aiy; local cell (column - col0) ny + row), without forming the union:
    a counting sort on the cell, then an insertion sort on gid inside each
    cell, as in canonical_permutation.  Returns (src, cells): src indexes
    the concatenation [a | b], cells are the local cells in that order."""
    na = ix.size
    nb = aix.size
    start = np.zeros(n_cells + 1, dtype=np.int64)
    n = nb
    for k in range(na):
        if keep[k]:
            start[(ix[k] - col0) * ny + iy[k] + 1] += 1
            n += 1
    for k in range(nb):
        start[(aix[k] - col0) * ny + aiy[k] + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    src = np.empty(n, dtype=np.int64)
    for k in range(na):
        if keep[k]:
            c = (ix[k] - col0) * ny + iy[k]
            src[fill[c]] = k
            fill[c] += 1
    for k in range(nb):
        c = (aix[k] - col0) * ny + aiy[k]
        src[fill[c]] = na + k
        fill[c] += 1
    # insertion sort on gid within each cell, over the particles rather than the
    # cells (src is sorted by cell now): a strip of mostly empty cells costs nothing
    cells = np.empty(n, dtype=np.int64)
    for p in range(n):
        key = src[p]
        c = (ix[key] - col0) * ny + iy[key] if key < na else (aix[key - na] - col0) * ny + aiy[key - na]
        # the insertion step of _insert_by_gid, written out: as a call per
        # particle it measured 3x slower here (5.4 against 1.7 ms at 92k)
        g = gid[key] if key < na else agid[key - na]
        q = p - 1
        lo = start[c]
        while q >= lo:
            other = src[q]
            if (gid[other] if other < na else agid[other - na]) <= g:
                break
            src[q + 1] = other
            q -= 1
        src[q + 1] = key
        cells[p] = c
    return src, cells


@njit(cache=True)
def _insert_by_gid(order, p, lo, gid, agid, na):
    """One insertion-sort step: move order[p] down into order[lo:p] (already
    in gid order) to its gid's place.  order indexes [a | b], whose gids are
    gid (the first na) and agid."""
    key = order[p]
    g = gid[key] if key < na else agid[key - na]
    q = p - 1
    while q >= lo:
        other = order[q]
        if (gid[other] if other < na else agid[other - na]) <= g:
            break
        order[q + 1] = other
        q -= 1
    order[q + 1] = key


@njit(cache=True)
def resort_permutation(old_cells, shift, ix, iy, keep, gid, aix, aiy, agid, col0, ny):
    """The result of union_permutation, found by merging instead of sorting.

    ``a`` (lattice columns/rows ix, iy) is in canonical order for its local
    cells as last sorted, ``old_cells`` (in today's local numbering after
    adding ``shift``).  The kept rows of a whose cell has not changed are
    still in (cell, gid) order among themselves; only the others (the
    *movers*: kept rows of a that changed cell, and all rows of b) need
    sorting, and they are few, since a step moves a particle a small
    fraction of a cell.  So: sort the movers by (cell, gid), then merge the
    two ordered sequences.  O(N + M log M) for M movers, with no pass over
    the cells.  Returns (src, cells, ok) with src and cells as
    union_permutation's; ok is False (and src, cells meaningless) if the
    unchanged rows were not in (cell, gid) order after all, i.e. a was not
    sorted for old_cells: the caller then sorts from scratch."""
    na = ix.size
    still, movers, mover_cell, ok = _still_and_movers(old_cells, shift, ix, iy, keep, gid,
                                                       aix, aiy, col0, ny)
    if not ok:
        return still, still, False
    order, ocell = _sorted_movers(movers, mover_cell, gid, agid, na)
    ns = still.size
    nm = order.size
    src = np.empty(ns + nm, np.int64)
    cells = np.empty(ns + nm, np.int64)
    i = 0
    j = 0
    for p in range(ns + nm):
        take_still = j >= nm
        if i < ns and j < nm:
            ka = still[i]
            ci = old_cells[ka] + shift
            if ci != ocell[j]:
                take_still = ci < ocell[j]
            else:
                kb = order[j]
                take_still = gid[ka] < (gid[kb] if kb < na else agid[kb - na])
        if take_still:
            src[p] = still[i]
            cells[p] = old_cells[still[i]] + shift
            i += 1
        else:
            src[p] = order[j]
            cells[p] = ocell[j]
            j += 1
    return src, cells, True


@njit(cache=True)
def _still_and_movers(old_cells, shift, ix, iy, keep, gid, aix, aiy, col0, ny):
    """For resort_permutation: the kept rows of a in an unchanged cell (in
    order), and the movers (indices into [a | b]) with their new cells.
    ok is False if the unchanged rows are not in (cell, gid) order."""
    na = ix.size
    nb = aix.size
    still = np.empty(na, np.int64)
    movers = np.empty(na + nb, np.int64)
    mover_cell = np.empty(na + nb, np.int64)
    ns = 0
    nm = 0
    for k in range(na):
        if keep[k]:
            c = (ix[k] - col0) * ny + iy[k]
            if c == old_cells[k] + shift:
                if ns > 0:  # the precondition, checked: (cell, gid) increasing
                    prev = still[ns - 1]
                    if c < old_cells[prev] + shift or (c == old_cells[prev] + shift
                                                       and gid[k] <= gid[prev]):
                        return still[:0], movers[:0], mover_cell[:0], False
                still[ns] = k
                ns += 1
            else:
                movers[nm] = k
                mover_cell[nm] = c
                nm += 1
    for k in range(nb):
        movers[nm] = na + k
        mover_cell[nm] = (aix[k] - col0) * ny + aiy[k]
        nm += 1
    return still[:ns], movers[:nm], mover_cell[:nm], True


@njit(cache=True)
def _sorted_movers(movers, mover_cell, gid, agid, na):
    """The movers in (cell, gid) order, with their cells: by cell (stable
    sort), then by gid inside each cell (a handful per cell)."""
    by_cell = np.argsort(mover_cell, kind="mergesort")
    order = movers[by_cell]
    ocell = mover_cell[by_cell]
    run = 0  # first mover of the current cell
    for p in range(1, order.size):
        if ocell[p] != ocell[p - 1]:
            run = p
        _insert_by_gid(order, p, run, gid, agid, na)
    return order, ocell


@njit(cache=True)
def gather_union(a, b, src, na):
    """out[k] = a[src[k]] if src[k] < na else b[src[k] - na]: rows of the
    concatenation [a | b] in the order src, without forming it."""
    out = np.empty(src.size, a.dtype)
    for k in range(src.size):
        s = src[k]
        out[k] = a[s] if s < na else b[s - na]
    return out


@njit(cache=True)
def cell_start_of_sorted(cell, n_cells):
    """cell_start of an array already sorted by cell."""
    cell_start = np.zeros(n_cells + 1, dtype=np.int64)
    for k in range(cell.size):
        cell_start[cell[k] + 1] += 1
    for c in range(n_cells):
        cell_start[c + 1] += cell_start[c]
    return cell_start


@njit(cache=True)
def count_neighbours(x, y, cell, cell_start, ny, ncols, radius, i0, i1, out):
    """Number of particles j != i within ``radius`` of each i in [i0, i1),
    found with the cell lists (used by tests against brute force)."""
    r2max = radius * radius
    for i in range(i0, i1):
        cx = cell[i] // ny
        cy = cell[i] - cx * ny
        cnt = 0
        for cc in range(max(cx - REACH, 0), min(cx + REACH, ncols - 1) + 1):
            lo, hi = column_range(cell_start, ny, cc, cy)
            for j in range(lo, hi):
                if j == i:
                    continue
                dx = x[i] - x[j]
                dy = y[i] - y[j]
                if dx * dx + dy * dy < r2max:
                    cnt += 1
        out[i - i0] = cnt
