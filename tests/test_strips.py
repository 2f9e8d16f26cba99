"""The strip cuts (psph.parallel.strips, pure numpy): every rank count the
lattice allows gets strips of at least the halo's width covering all the
columns, for any weights, and where the width rule does not bind each cut
lies within half a column's weight of its share of the total."""
import numpy as np
import pytest

from psph.errors import DecompositionError
from psph.parallel.strips import balanced_cuts, check_rank_count, imbalance, max_ranks, owner_of_columns


def weight_profiles(nx, rng):
    """Uniform, one spike, all the load at either end, empty columns, random."""
    spike = np.zeros(nx)
    spike[nx // 3] = 1000.0
    left = np.where(np.arange(nx) < 3, 50.0, 0.0)
    return {"uniform": np.ones(nx), "spike": spike, "left": left, "right": left[::-1].copy(),
            "gaps": np.where(np.arange(nx) % 4 == 0, 7.0, 0.0), "random": rng.random(nx) * 10.0}


@pytest.mark.parametrize("nx", [1, 2, 7, 40])
@pytest.mark.parametrize("min_width", [1, 2, 3])
def test_cuts_cover_the_lattice_in_strips_of_at_least_the_halo_width(nx, min_width):
    rng = np.random.default_rng(nx * 10 + min_width)
    for name, w in weight_profiles(nx, rng).items():
        for n_ranks in range(1, max_ranks(nx, min_width) + 1):
            if n_ranks * min_width > nx:  # max_ranks is 1 for a lattice narrower than the halo
                continue
            cuts = balanced_cuts(w, n_ranks, min_width)
            assert cuts.size == n_ranks + 1 and cuts[0] == 0 and cuts[-1] == nx, (name, cuts)
            assert np.diff(cuts).min() >= min_width, (name, n_ranks, cuts)


def test_cuts_split_the_weight_evenly_where_the_width_rule_does_not_bind():
    """Cut r is the column boundary nearest to r/n of the cumulative weight:
    at most half a column's weight from it when no strip is at its minimum."""
    rng = np.random.default_rng(7)
    w = 1.0 + rng.random(200)
    cum = np.concatenate([[0.0], np.cumsum(w)])
    for n_ranks in (2, 3, 5, 8):
        cuts = balanced_cuts(w, n_ranks, 1)
        for r in range(1, n_ranks):
            assert abs(cum[cuts[r]] - cum[-1] * r / n_ranks) <= 0.5 * w.max(), (n_ranks, r)


def test_too_many_ranks_is_a_decomposition_error_naming_the_limit():
    assert max_ranks(40, 3) == 13
    check_rank_count(13, 40, 3, 0.1)
    with pytest.raises(DecompositionError, match="14 ranks is too many .* at most 13 rank"):
        check_rank_count(14, 40, 3, 0.1)
    with pytest.raises(DecompositionError):
        balanced_cuts(np.ones(40), 14, 3)


def test_owner_and_imbalance():
    cuts = np.array([0, 3, 3 + 4, 10])
    columns = np.arange(10)
    brute = np.array([max(r for r in range(3) if cuts[r] <= c) for c in columns])
    assert np.array_equal(owner_of_columns(cuts, columns), brute)
    assert imbalance(np.array([1.0, 1.0, 1.0])) == 0.0
    assert imbalance(np.array([3.0, 1.0])) == 0.5  # max 3 over mean 2
    assert imbalance(np.zeros(2)) == 0.0
