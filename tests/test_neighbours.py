"""Cell lists against brute force, and the canonical (cell, gid) order."""
import numpy as np

from psph.physics.neighbours import (Lattice, canonical_permutation, cell_columns_rows,
                                     cell_start_of_sorted, count_neighbours, strip_moves)


def _cells(x, y, lat):
    ix = np.empty(x.size, np.int64)
    iy = np.empty(x.size, np.int64)
    first_out = cell_columns_rows(x, y, lat.x0, lat.y0, lat.cs, lat.nx, lat.ny, ix, iy)
    return ix, iy, first_out


def test_cell_lists_match_brute_force():
    rng = np.random.default_rng(1)
    n = 1500
    x = rng.uniform(-0.3, 1.7, n)
    y = rng.uniform(0.0, 0.9, n)
    radius = 0.07
    lat = Lattice.covering(-0.3, 1.7, 0.0, 0.9, radius)
    ix, iy, first_out = _cells(x, y, lat)
    assert first_out == -1
    gid = rng.permutation(n).astype(np.int64)
    cell = ix * lat.ny + iy
    perm, cs = canonical_permutation(cell, gid, lat.nx * lat.ny)
    xs, ys = x[perm], y[perm]
    counts = np.zeros(n, np.int64)
    count_neighbours(xs, ys, cell[perm], cs, lat.ny, lat.nx, radius, 0, n, counts)
    d2 = (xs[:, None] - xs[None, :]) ** 2 + (ys[:, None] - ys[None, :]) ** 2
    brute = (d2 < radius**2).sum(axis=1) - 1
    np.testing.assert_array_equal(counts, brute)


def test_strip_moves_match_searchsorted_over_the_cuts():
    """Each rank's stay mask, leavers, their owners and the first far jump
    (owner not a neighbour) equal numpy's searchsorted over the cuts."""
    rng = np.random.default_rng(5)
    cuts = np.array([0, 3, 4, 9, 15, 20], dtype=np.int64)
    ix = rng.integers(0, 20, 400).astype(np.int64)
    for rank in range(cuts.size - 1):
        owner = np.searchsorted(cuts, ix, side="right") - 1
        stay, leaving, dest, first_far = strip_moves(ix, cuts, rank)
        np.testing.assert_array_equal(stay, owner == rank)
        np.testing.assert_array_equal(leaving, np.flatnonzero(owner != rank))
        np.testing.assert_array_equal(dest, owner[owner != rank])
        far = np.flatnonzero(np.abs(owner - rank) > 1)
        assert first_far == (far[0] if far.size else -1)
    near = np.array([5, 3, 8, 9, 4], dtype=np.int64)  # rank 2 and its neighbours only
    assert strip_moves(near, cuts, 2)[3] == -1


def test_canonical_order_is_cell_then_gid():
    rng = np.random.default_rng(2)
    n = 800
    cell = rng.integers(0, 37, n)
    gid = rng.permutation(10 * n)[:n].astype(np.int64)
    perm, cs = canonical_permutation(cell, gid, 37)
    np.testing.assert_array_equal(perm, np.lexsort((gid, cell)))
    np.testing.assert_array_equal(cs, cell_start_of_sorted(np.sort(cell), 37))
    assert cs[0] == 0 and cs[-1] == n


def test_particles_outside_the_lattice_are_reported():
    lat = Lattice.covering(0.0, 1.0, 0.0, 1.0, 0.25)
    x = np.array([0.5, 0.5, 1.2, np.nan])
    y = np.array([0.5, 0.99, 0.5, 0.5])
    _, _, first_out = _cells(x, y, lat)
    assert first_out == 2
    _, _, first_out = _cells(x[[0, 1, 3]], y[[0, 1, 3]], lat)
    assert first_out == 2  # NaN is outside too


def test_gather_union_equals_concatenate_then_take():
    """The one-pass gather of migration: rows of [a | b] in a given order."""
    from psph.physics.neighbours import gather_union

    rng = np.random.default_rng(11)
    for dtype in (np.float64, np.int8, np.int64):
        a = rng.integers(-100, 100, 50).astype(dtype)
        b = rng.integers(-100, 100, 20).astype(dtype)
        src = rng.permutation(70)[:60]
        got = gather_union(a, b, src, a.size)
        assert got.dtype == dtype
        assert np.array_equal(got, np.concatenate([a, b])[src])


def test_union_permutation_is_the_canonical_order_of_the_union():
    """Migration's sort: the kept rows of a and all rows of b in (cell, gid)
    order, as indices into [a | b], with their local cells."""
    from psph.physics.neighbours import union_permutation

    rng = np.random.default_rng(12)
    ny, col0, ncols = 7, 3, 9
    na, nb = 900, 60
    ix = rng.integers(col0, col0 + ncols, na)
    iy = rng.integers(0, ny, na)
    aix = rng.integers(col0, col0 + ncols, nb)
    aiy = rng.integers(0, ny, nb)
    gids = rng.permutation(5 * (na + nb))[:na + nb].astype(np.int64)
    keep = rng.random(na) < 0.9
    src, cells = union_permutation(ix, iy, keep, gids[:na], aix, aiy, gids[na:], col0, ny,
                                   ncols * ny)
    cell_all = np.concatenate([(ix - col0) * ny + iy, (aix - col0) * ny + aiy])
    rows = np.concatenate([np.flatnonzero(keep), na + np.arange(nb)])
    expected = rows[np.lexsort((gids[rows], cell_all[rows]))]
    np.testing.assert_array_equal(src, expected)
    np.testing.assert_array_equal(cells, cell_all[expected])


def _sorted_rows_with_movers(rng, na, nb, ny, col0, ncols, move_fraction):
    """A sorted by its old cells, then some of its rows moved to other cells;
    plus arrivals b.  Returns the arguments of resort_permutation and the
    expected canonical order of the union."""
    gids = rng.permutation(5 * (na + nb))[:na + nb].astype(np.int64)
    ix = rng.integers(col0, col0 + ncols, na)
    iy = rng.integers(0, ny, na)
    old = (ix - col0) * ny + iy
    order = np.lexsort((gids[:na], old))
    ix, iy, old, ga = ix[order], iy[order], old[order], gids[:na][order]
    moved = rng.random(na) < move_fraction
    ix[moved] = np.clip(ix[moved] + rng.integers(-1, 2, moved.sum()), col0, col0 + ncols - 1)
    iy[moved] = np.clip(iy[moved] + rng.integers(-1, 2, moved.sum()), 0, ny - 1)
    aix = rng.integers(col0, col0 + ncols, nb)
    aiy = rng.integers(0, ny, nb)
    keep = rng.random(na) < 0.95
    cell_all = np.concatenate([(ix - col0) * ny + iy, (aix - col0) * ny + aiy])
    g_all = np.concatenate([ga, gids[na:]])
    rows = np.concatenate([np.flatnonzero(keep), na + np.arange(nb)])
    expected = rows[np.lexsort((g_all[rows], cell_all[rows]))]
    return (old, ix, iy, keep, ga, aix, aiy, gids[na:]), expected, cell_all[expected]


def test_resort_permutation_merges_the_movers_into_the_canonical_order():
    """Migration's re-sort: the particles that changed cell (and the arrivals)
    merged into the rest gives exactly the (cell, gid) order of the union,
    for a few or many movers, and with the strip's first column moved (shift)."""
    from psph.physics.neighbours import resort_permutation

    rng = np.random.default_rng(13)
    ny, col0, ncols = 7, 3, 9
    for move_fraction, nb, dcol in ((0.01, 5, 0), (0.3, 60, 0), (0.05, 0, 2), (1.0, 40, -1)):
        (old, ix, iy, keep, ga, aix, aiy, gb), expected, cells_expected = \
            _sorted_rows_with_movers(rng, 900, nb, ny, col0, ncols, move_fraction)
        # the strip's first column moves from col0 - dcol to col0: old local cells shift
        src, cells, ok = resort_permutation(old + dcol * ny, -dcol * ny, ix, iy, keep, ga,
                                            aix, aiy, gb, col0, ny)
        assert ok
        np.testing.assert_array_equal(src, expected)
        np.testing.assert_array_equal(cells, cells_expected)


def test_resort_permutation_refuses_rows_out_of_their_recorded_order():
    """If the owned rows are not in the order their recorded cells imply (the
    precondition), it says so instead of returning a wrong order."""
    from psph.physics.neighbours import resort_permutation

    rng = np.random.default_rng(14)
    (old, ix, iy, keep, ga, aix, aiy, gb), _, _ = _sorted_rows_with_movers(
        rng, 300, 10, 7, 0, 9, 0.0)
    keep[:] = True
    swap = np.array([150, 10])  # two unmoved rows in different cells, out of order
    for arr in (old, ix, iy, ga):
        arr[[10, 150]] = arr[swap]
    _, _, ok = resort_permutation(old, 0, ix, iy, keep, ga, aix, aiy, gb, 0, 7)
    assert not ok
