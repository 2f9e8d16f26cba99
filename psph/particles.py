"""Particle containers (struct of arrays).

:class:`Particles` holds the particles a rank *owns*: flat numpy arrays, one
row per particle, with a fixed-for-life unique global id ``gid`` (dense:
0..N-1 over the whole run).  The per-step :class:`NeighbourView` is what the
kernels see: the owned particles together with their ghosts, all sorted in
the canonical (cell, gid) order.  Because cells are numbered x-major and a
rank owns a strip of columns, that order is [left ghosts | owned | right
ghosts]: the owned particles are the contiguous range [o0, o1) of the view.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from psph.physics.neighbours import REACH, cell_start_of_sorted

FLOAT_FIELDS = ("x", "y", "vx", "vy", "rho", "p", "m", "ax", "ay", "drho", "bx", "by")
ALL_FIELDS = FLOAT_FIELDS + ("kind", "gid", "body")


@dataclass(eq=False)
class Particles:
    """Owned particles.  ``ax, ay, drho`` are the rates of the last force
    evaluation (the integrator's state: kick-drift-kick reuses them).  Body
    particles carry their body index ``body`` (-1 for all others) and their
    fixed body-frame offset (bx, by) from the body's centre of gravity."""

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    m: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    drho: np.ndarray
    bx: np.ndarray
    by: np.ndarray
    kind: np.ndarray  # int8: 0 fluid, 1 wall, 2 body
    gid: np.ndarray   # int64
    body: np.ndarray  # int8: body index, -1 if not a body particle

    @property
    def n(self) -> int:
        return int(self.gid.size)

    @classmethod
    def empty(cls, n: int = 0) -> "Particles":
        arrays = {f: np.zeros(n) for f in FLOAT_FIELDS}
        return cls(**arrays, kind=np.zeros(n, np.int8), gid=np.zeros(n, np.int64),
                   body=np.full(n, -1, np.int8))

    @classmethod
    def from_arrays(cls, **arrays: np.ndarray) -> "Particles":
        """Build from any subset of fields (missing float fields are zero)."""
        n = len(arrays["gid"])
        out = cls.empty(n)
        for name, value in arrays.items():
            setattr(out, name, np.ascontiguousarray(value, dtype=getattr(out, name).dtype))
        return out

    def arrays(self) -> dict[str, np.ndarray]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def take(self, index: np.ndarray) -> "Particles":
        """A new container with the rows ``index`` (an index or boolean array)."""
        return Particles(**{k: v[index] for k, v in self.arrays().items()})

    def reorder(self, perm: np.ndarray) -> None:
        """Permute all rows in place (new arrays, same object)."""
        for k, v in self.arrays().items():
            setattr(self, k, v[perm])

    @classmethod
    def concat(cls, parts: list["Particles"]) -> "Particles":
        if not parts:
            return cls.empty()
        return cls(**{k: np.concatenate([getattr(p, k) for p in parts])
                      for k in parts[0].arrays()})


@dataclass(eq=False)
class NeighbourView:
    """Owned particles and ghosts in canonical order, with their cell lists.

    ``cell`` is the local linear cell index (column - col0) * ny + row,
    ``cell_start`` the start of each local cell, ``ncols`` the number of local
    columns.  In a one-rank run the arrays are the owned arrays themselves
    (no copy).
    """

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    m: np.ndarray
    kind: np.ndarray
    gid: np.ndarray
    cell: np.ndarray
    cell_start: np.ndarray
    ny: int
    ncols: int
    col0: int
    x0: float  # lower left corner of local cell 0 (local column 0, row 0)
    y0: float
    cs: float  # cell size
    o0: int
    o1: int
    halo: tuple = (slice(0, 0), slice(0, 0))  # owned rows sent to (left, right)

    @property
    def n(self) -> int:
        return int(self.gid.size)

    def strip(self, c1: int, c2: int) -> "NeighbourView":
        """The view a rank owning local columns [c1, c2) of this view would
        hold: those columns and REACH ghost columns either side (clipped to
        the lattice).  Cells are numbered x-major, so it is a slice of this
        view (its arrays are views into this one's; cells renumbered)."""
        ny = self.ny
        g0, g1 = max(c1 - REACH, 0), min(c2 + REACH, self.ncols)
        lo, hi = int(self.cell_start[g0 * ny]), int(self.cell_start[g1 * ny])
        cell = self.cell[lo:hi] - g0 * ny
        cut = {f: getattr(self, f)[lo:hi] for f in ("x", "y", "vx", "vy", "rho", "p", "m",
                                                     "kind", "gid")}
        return NeighbourView(**cut, cell=cell, cell_start=cell_start_of_sorted(cell, (g1 - g0) * ny),
                             ny=ny, ncols=g1 - g0, col0=self.col0 + g0,
                             x0=self.x0 + g0 * self.cs, y0=self.y0, cs=self.cs,
                             o0=int(self.cell_start[c1 * ny]) - lo,
                             o1=int(self.cell_start[c2 * ny]) - lo)
