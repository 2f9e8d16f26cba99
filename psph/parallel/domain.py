"""The strip-decomposed particle domain of one rank.

:class:`StripDomain` owns the decomposition state (lattice, cuts) and moves
particles: the initial distribution, migration after each drift, load
rebalancing, the canonical sort, and the halo that turns the owned
particles into a :class:`~psph.particles.NeighbourView`.  Ghost particles
are the owned particles of the neighbouring strips within one lattice
interaction radius (REACH lattice columns) of the shared cut.
"""
from __future__ import annotations

import time

import numpy as np

from psph.errors import BlowUpError, MigrationError
from psph.parallel import strips
from psph.parallel.comm import Comm
from psph.parallel.halo import alltoallv_rows, exchange_with_neighbours, pack
from psph.particles import ALL_FIELDS, NeighbourView, Particles
from psph.physics.neighbours import (REACH, Lattice, canonical_permutation, cell_columns_rows,
                                     cell_start_of_sorted, gather_union, resort_permutation,
                                     strip_moves, union_permutation)

HALO_COLUMNS = REACH  # lattice columns within one interaction radius of a cut
VIEW_FIELDS = ("x", "y", "vx", "vy", "rho", "m", "kind", "gid")


class StripDomain:
    """Decomposition of the global lattice into strips of columns."""

    def __init__(self, comm: Comm, lattice: Lattice, boundary_weight: float,
                 rebalance_threshold: float) -> None:
        self.comm = comm
        self.lattice = lattice
        self.boundary_weight = boundary_weight
        self.rebalance_threshold = rebalance_threshold
        strips.check_rank_count(comm.size, lattice.nx, HALO_COLUMNS, lattice.cs)
        self.cuts = np.linspace(0, lattice.nx, comm.size + 1).astype(np.int64)
        self.seconds = {"halo": 0.0, "migrate": 0.0, "sort": 0.0}  # wall time spent, by kind
        self.n_rebalanced = 0
        # local cells of the owned particles as last sorted, keyed by their x array and col0
        self._cells: tuple[np.ndarray, int, np.ndarray] | None = None

    # ------------------------------------------------------------ geometry
    @property
    def col0(self) -> int:
        """First local column of the view (the halo columns left of the strip)."""
        return int(self.cuts[self.comm.rank]) - HALO_COLUMNS

    @property
    def ncols(self) -> int:
        r = self.comm.rank
        return int(self.cuts[r + 1] - self.cuts[r]) + 2 * HALO_COLUMNS

    def columns_rows(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        lat = self.lattice
        ix = np.empty(x.size, np.int64)
        iy = np.empty(x.size, np.int64)
        first_out = cell_columns_rows(x, y, lat.x0, lat.y0, lat.cs, lat.nx, lat.ny, ix, iy)
        return ix, iy, int(first_out)

    def local_cells(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        ix, iy, _ = self.columns_rows(x, y)
        return (ix - self.col0) * self.lattice.ny + iy

    # ----------------------------------------------------- distribution
    def column_weights(self, owned: Particles) -> np.ndarray:
        """Global cost per lattice column: fluid particles weigh 1, wall and
        body particles ``boundary_weight`` (integer counts are reduced, so
        every rank computes the same weights)."""
        ix, _, _ = self.columns_rows(owned.x, owned.y)
        nx = self.lattice.nx
        fluid = owned.kind == 0
        counts = np.concatenate([np.bincount(ix[fluid], minlength=nx),
                                 np.bincount(ix[~fluid], minlength=nx)])
        total = self.comm.sum_int(counts)
        return total[:nx] + self.boundary_weight * total[nx:]

    def distribute(self, everything: Particles) -> Particles:
        """Initial distribution: every rank holds all particles (the case
        builder is deterministic) and keeps those of its strip."""
        ix, _, first_out = self.columns_rows(everything.x, everything.y)
        if first_out >= 0:
            raise BlowUpError(f"particle gid {everything.gid[first_out]} starts outside the domain")
        fluid = everything.kind == 0
        nx = self.lattice.nx
        weights = (np.bincount(ix[fluid], minlength=nx)
                   + self.boundary_weight * np.bincount(ix[~fluid], minlength=nx))
        self.cuts = strips.balanced_cuts(weights, self.comm.size, HALO_COLUMNS)
        mine = strips.owner_of_columns(self.cuts, ix) == self.comm.rank
        owned = everything.take(mine)
        self.sort(owned)
        return owned

    def adopt(self, particles: Particles) -> Particles:
        """Take over particles held by arbitrary ranks (e.g. slabs of a
        checkpoint read in gid order): balance the cuts on them and hand each
        particle to the rank that owns its column."""
        _, _, first_out = self.columns_rows(particles.x, particles.y)
        self.raise_everywhere(_outside(particles, first_out, "lies outside"))
        self.cuts = strips.balanced_cuts(self.column_weights(particles), self.comm.size,
                                         HALO_COLUMNS)
        return self._move(particles, allow_far=True)

    def local_load(self, owned: Particles) -> float:
        """This rank's cost: fluid particles 1, boundary particles boundary_weight."""
        n_fluid = int(np.count_nonzero(owned.kind == 0))
        return n_fluid + self.boundary_weight * (owned.n - n_fluid)

    def load_imbalance(self, owned: Particles) -> float:
        loads = np.array(self.comm.allgather(self.local_load(owned)))
        return strips.imbalance(loads)

    def rebalance(self, owned: Particles) -> tuple[Particles, bool]:
        """New cuts if the imbalance exceeds the threshold (particles move to
        their new owners, possibly several strips away)."""
        if self.comm.size == 1 or self.load_imbalance(owned) <= self.rebalance_threshold:
            return owned, False
        self.cuts = strips.balanced_cuts(self.column_weights(owned), self.comm.size, HALO_COLUMNS)
        self.n_rebalanced += 1
        return self._move(owned, allow_far=True), True

    def migrate(self, owned: Particles) -> Particles:
        """After a drift: hand particles that left the strip to their owner."""
        return self._move(owned, allow_far=False)

    def _move(self, owned: Particles, allow_far: bool) -> Particles:
        t0 = time.perf_counter()
        ix, iy, first_out = self.columns_rows(owned.x, owned.y)
        problem = _outside(owned, first_out, "left")
        if self.comm.size == 1:  # nowhere to go: only the domain check
            self.raise_everywhere(problem)
            stay, arrived = np.ones(owned.n, dtype=np.bool_), Particles.empty(0)
        else:
            # (a particle outside the lattice has column 0 here; its error is raised below)
            stay, leaving, dest, first_far = strip_moves(ix, self.cuts, self.comm.rank)
            if problem is None and not allow_far and first_far >= 0:
                problem = self._far_jump(owned, first_far,
                                         int(dest[np.searchsorted(leaving, first_far)]))
            self.raise_everywhere(problem)
            rows = pack([getattr(owned, f) for f in ALL_FIELDS], leaving)
            arrived = unpack_particles(alltoallv_rows(self.comm, rows, dest))
        t1 = time.perf_counter()
        owned = self._sorted_union(owned, ix, iy, stay, arrived)
        self.seconds["migrate"] += t1 - t0
        self.seconds["sort"] += time.perf_counter() - t1
        return owned

    def _far_jump(self, owned: Particles, k: int, dest: int) -> tuple[str, str]:
        """The error for particle k, whose new owner ``dest`` is not this rank
        or a neighbour."""
        return ("MigrationError", f"particle gid {owned.gid[k]} at x = {owned.x[k]:.6g} m "
                f"skipped a whole strip in one step (rank {self.comm.rank} -> {dest})")

    def _sorted_union(self, owned: Particles, ix: np.ndarray, iy: np.ndarray, stay: np.ndarray,
                      arrived: Particles) -> Particles:
        """The rows ``stay`` of ``owned`` (lattice columns/rows ix, iy) and all
        of ``arrived``, in canonical order, gathered in one pass per field (no
        intermediate concatenation).  If owned is still in the order of its
        last sort (the step moved it in place), the order is found by merging
        the few particles that changed cell into the rest (resort_permutation);
        otherwise by a counting sort."""
        aix, aiy, _ = self.columns_rows(arrived.x, arrived.y)
        ny, ok = self.lattice.ny, False
        if self._cells is not None and self._cells[0] is owned.x:  # sorted for these cells
            shift = (self._cells[1] - self.col0) * ny  # old local cell -> today's local cell
            src, cells, ok = resort_permutation(self._cells[2], shift, ix, iy, stay, owned.gid,
                                                aix, aiy, arrived.gid, self.col0, ny)
        if not ok:
            src, cells = union_permutation(ix, iy, stay, owned.gid, aix, aiy, arrived.gid,
                                           self.col0, ny, self.ncols * ny)
        union = Particles(**{f: gather_union(getattr(owned, f), getattr(arrived, f), src, owned.n)
                             for f in ALL_FIELDS})
        self._remember_cells(union, cells)
        return union

    def raise_everywhere(self, problem: tuple[str, str] | None) -> None:
        """Collective: if any rank has a (error class name, message) problem,
        every rank raises the lowest failing rank's error."""
        if not self.comm.any(problem is not None):
            return
        for p in self.comm.allgather(problem):
            if p is not None:
                cls = BlowUpError if p[0] == "BlowUpError" else MigrationError
                raise cls(p[1])

    # ------------------------------------------------------------- order
    def sort(self, owned: Particles, cell: np.ndarray | None = None) -> None:
        """Put the owned particles in canonical (cell, gid) order, in place
        (``cell``: their local cells, if already known)."""
        if owned.n == 0:
            return
        if cell is None:
            cell = self.local_cells(owned.x, owned.y)
        perm, _ = canonical_permutation(cell, owned.gid, self.ncols * self.lattice.ny)
        owned.reorder(perm)
        self._remember_cells(owned, cell[perm])

    def rows_moved(self, before: Particles, after: Particles) -> None:
        """``after`` holds the rows of ``before`` in the same order, only moved
        (the drift writes new position arrays): the cells recorded for
        ``before`` are still those its rows are sorted by, so the migration
        can re-sort ``after`` by merging (_sorted_union)."""
        if self._cells is not None and self._cells[0] is before.x and after.n == before.n:
            self._cells = (after.x,) + self._cells[1:]

    def _remember_cells(self, owned: Particles, cells: np.ndarray) -> None:
        self._cells = (owned.x, self.col0, cells)

    def owned_cells(self, owned: Particles) -> np.ndarray:
        """Local cells of the (sorted) owned particles: those computed when
        they were last sorted or migrated, as long as that was for the same
        position array and the same cuts.  The time step moves particles only
        before migrating them, so a view never needs the cells recomputed."""
        if self._cells is not None and self._cells[0] is owned.x and self._cells[1] == self.col0:
            return self._cells[2]
        cells = self.local_cells(owned.x, owned.y)
        self._remember_cells(owned, cells)
        return cells

    # -------------------------------------------------------------- halo
    def _halo_slices(self, owned: Particles) -> tuple[slice, slice]:
        """Owned rows in the first and the last column of the strip (owned is
        sorted, so these are a prefix and a suffix).  With one rank there is
        no neighbour to send them to."""
        if self.comm.size == 1:
            return slice(0, 0), slice(owned.n, owned.n)
        cells = self.owned_cells(owned)
        ny, r = self.lattice.ny, self.comm.rank
        # local column c = global column - col0: the strip's first HALO_COLUMNS columns
        # are c < 2 HALO_COLUMNS, its last ones c >= its width
        left_end = int(np.searchsorted(cells, 2 * HALO_COLUMNS * ny, side="left"))
        width = int(self.cuts[r + 1] - self.cuts[r])
        right_begin = int(np.searchsorted(cells, width * ny, side="left"))
        return slice(0, left_end), slice(right_begin, owned.n)

    def build_view(self, owned: Particles, vx: np.ndarray, vy: np.ndarray,
                   rho: np.ndarray) -> NeighbourView:
        """Owned particles (with the given velocity and density fields) plus
        their ghosts from both neighbours, in canonical order."""
        t0 = time.perf_counter()
        fields = [owned.x, owned.y, vx, vy, rho, owned.m, owned.kind, owned.gid]
        left, right = self._halo_slices(owned)
        from_left, from_right = exchange_with_neighbours(self.comm, pack(fields, left),
                                                         pack(fields, right))
        nl, nr = from_left.shape[0], from_right.shape[0]
        if nl == 0 and nr == 0:
            arrays = dict(zip(VIEW_FIELDS, fields))
        else:
            arrays = {}
            for c, name in enumerate(VIEW_FIELDS):
                own = fields[c]
                arrays[name] = np.concatenate([from_left[:, c].astype(own.dtype), own,
                                               from_right[:, c].astype(own.dtype)])
        self.seconds["halo"] += time.perf_counter() - t0
        own_cells = self.owned_cells(owned)
        cell = (own_cells if nl == 0 and nr == 0 else
                np.concatenate([self.local_cells(from_left[:, 0], from_left[:, 1]), own_cells,
                                self.local_cells(from_right[:, 0], from_right[:, 1])]))
        n_cells = self.ncols * self.lattice.ny
        view = NeighbourView(**arrays, p=np.zeros(cell.size), cell=cell,
                             cell_start=cell_start_of_sorted(cell, n_cells),
                             ny=self.lattice.ny, ncols=self.ncols, col0=self.col0,
                             x0=self.lattice.x0 + self.col0 * self.lattice.cs,
                             y0=self.lattice.y0, cs=self.lattice.cs,
                             o0=nl, o1=nl + owned.n, halo=(left, right))
        return view

    def refresh(self, view: NeighbourView, arrays: tuple[np.ndarray, ...]) -> None:
        """Re-send the halo rows of ``arrays`` (laid out like the view's fields:
        ghosts, owned rows [o0, o1), ghosts) to the neighbours and overwrite the
        ghosts' values (the ghost set itself is unchanged)."""
        if self.comm.size == 1:
            return
        t0 = time.perf_counter()
        left, right = view.halo
        o0, o1 = view.o0, view.o1
        owned_part = [arr[o0:o1] for arr in arrays]
        from_left, from_right = exchange_with_neighbours(self.comm, pack(owned_part, left),
                                                         pack(owned_part, right))
        for c, arr in enumerate(arrays):
            arr[:o0] = from_left[:, c]
            arr[o1:] = from_right[:, c]
        self.seconds["halo"] += time.perf_counter() - t0


def _outside(particles: Particles, k: int, verb: str) -> tuple[str, str] | None:
    """The problem report for particle k outside the lattice (k < 0: none)."""
    if k < 0:
        return None
    of_body = f" (of body {particles.body[k]})" if particles.body[k] >= 0 else ""
    return ("BlowUpError", f"particle gid {particles.gid[k]}{of_body} {verb} the domain at "
            f"x = {particles.x[k]:.6g}, y = {particles.y[k]:.6g} m")


def unpack_particles(rows: np.ndarray) -> Particles:
    """Inverse of packing all particle fields (ALL_FIELDS order)."""
    return Particles.from_arrays(**{name: rows[:, c] for c, name in enumerate(ALL_FIELDS)})
