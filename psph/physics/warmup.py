"""Compile (or load from numba's on-disk cache) every kernel on tiny inputs
of the exact argument types the solver uses.  With several ranks, rank 0
runs this first and the others after a barrier, so that only one process
ever writes a cache file (numba's cache is not safe for concurrent writers)."""
from __future__ import annotations

import numpy as np

from psph.physics.body import body_particle_forces
from psph.physics.boundary import copy_boundary_values, extrapolate_boundary
from psph.physics.density import paei_density, shepard_density
from psph.physics.fluid import eos_pressure, fluid_rates
from psph.physics.guard import first_unphysical
from psph.physics.integrate import half_kick, kick_drift, max_speed2, predict
from psph.physics.neighbours import (canonical_permutation, cell_columns_rows, cell_start_of_sorted,
                                     gather_union, resort_permutation, strip_moves,
                                     union_permutation)
from psph.physics.summation import column_partials


def compile_kernels() -> None:
    n = 4
    x = np.array([0.1, 0.2, 0.1, 0.2])
    y = np.array([0.1, 0.1, 0.2, 0.2])
    f = np.ones(n)
    z = np.zeros(n)
    kind = np.array([0, 0, 1, 1], dtype=np.int8)
    gid = np.arange(n, dtype=np.int64)
    ix = np.empty(n, np.int64)
    iy = np.empty(n, np.int64)
    cell_columns_rows(x, y, 0.0, 0.0, 1.0, 1, 1, ix, iy)
    ghosts = np.stack([x, y], axis=1)  # ghost positions arrive as columns of a packed matrix
    cell_columns_rows(ghosts[:, 0], ghosts[:, 1], 0.0, 0.0, 1.0, 1, 1, ix, iy)
    cell = np.zeros(n, np.int64)
    canonical_permutation(cell, gid, 1)
    union_permutation(ix, iy, kind == 0, gid, ix, iy, gid, 0, 1, 1)
    resort_permutation(cell, 0, ix, iy, kind == 0, gid, ix, iy, gid, 0, 1)
    cs = cell_start_of_sorted(cell, 1)
    strip_moves(ix, np.array([0, 1], dtype=np.int64), 0)
    for a in (x, kind, gid):  # the dtypes of the particle fields
        gather_union(a, a, gid, n)
    p = np.zeros(n)
    eos_pressure(f.copy(), kind, 1.0, 1.0, 7.0, p)
    extrapolate_boundary(x, y, f.copy(), p, kind, cell, cs, 1, 1, 0, n,
                         0.1, 0, 0.0, -1.0, z, z, 1.0, 1.0, 7.0, False, z, z, True,
                         z.copy(), z.copy())
    copy_boundary_values(kind, p, f, 0, p.copy(), f.copy())
    fluid_rates(x, y, z, z, f, p, f, kind, cell, cs, 1, 1, 0, n,
                0.1, 0, 1.0, 0.01, 1e-6, 0.0, -1.0, 0, 0.1, 1, z, z,
                z.copy(), z.copy(), z.copy())
    # one compiled specialisation serves both fits (`linear` is a bool argument)
    paei_density(x, y, f, f, kind, cell, cs, 1, 1, 0.0, 0.0, 1.0, 0, n, 0.2, False, True, z.copy())
    shepard_density(x, y, f, f, kind, cell, cs, 1, 1, 0, n, 0.1, 0, z.copy())
    half_kick(z.copy(), z.copy(), f.copy(), z, z, z, kind, 0.1)
    kick_drift(x, y, z, z, f, z, z, z, kind, 0.1)
    predict(z, z, f, z, z, z, kind, 0.1)
    max_speed2(z, z, kind)
    first_unphysical(x, y, z, z, f, z, z, z, kind, 0.0, 1.0, 0.0, 1.0, 0.5, 2.0,
                     np.full(n, -1, np.int8), np.zeros(1, np.bool_), 0.0, 1.0, 0.0, 0.05)
    column_partials(np.stack([x, y], axis=1))
    body_particle_forces(x, y, z, z, f, p, f, kind, cell, cs, 1, 1, 0, n,
                         0.1, 0, 1.0, 0.01, 1e-6, 0, 1, z, z, z.copy(), z.copy())
