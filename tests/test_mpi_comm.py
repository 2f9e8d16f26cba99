"""MPI: reductions, exact sums and collective errors (run under mpirun -n 2)."""
import math

import numpy as np
import pytest

from psph.errors import ConfigError
from psph.parallel.halo import alltoallv_rows, exchange_with_neighbours

pytestmark = pytest.mark.mpi(min_size=2)


def test_min_max_are_global(comm):
    v = np.array([float(comm.rank), -float(comm.rank)])
    assert list(comm.min(v)) == [0.0, -(comm.size - 1.0)]
    assert list(comm.max(v)) == [comm.size - 1.0, 0.0]
    assert comm.any(comm.rank == comm.size - 1) is True
    assert comm.any(False) is False


def test_ranks_on_this_node_counts_the_job_on_one_machine(comm):
    """run/test's MPI pass runs every rank on this machine: the memory check
    (check_memory) multiplies the per-rank estimate by this count."""
    assert comm.ranks_on_this_node() == comm.size


def test_exact_sum_independent_of_split(comm):
    """Terms with a huge dynamic range: naive summation depends on the order,
    fsum over the gathered terms does not."""
    rng = np.random.default_rng(42)
    terms = rng.normal(size=(5000, 2)) * 10.0 ** rng.integers(-12, 12, size=(5000, 2))
    mine = terms[comm.rank::comm.size]  # an arbitrary split over ranks
    got = comm.exact_sums(mine)
    expected = [math.fsum(terms[:, c]) for c in range(2)]
    assert list(got) == expected
    # a split for which rank-wise partial sums would give another answer
    tricky = np.array([[1e16], [1.0], [-1e16], [1.0]])
    assert comm.exact_sums(tricky[comm.rank::comm.size])[0] == 2.0
    assert (1e16 + 1.0) + (-1e16 + 1.0) != 2.0


def test_agree_raises_the_same_error_everywhere(comm):
    def fails_on_last_rank():
        if comm.rank == comm.size - 1:
            raise ConfigError("bad value on the last rank")
        return 1
    with pytest.raises(ConfigError, match="bad value on the last rank"):
        comm.agree(fails_on_last_rank)
    assert comm.agree(lambda: comm.rank) == comm.rank


def test_neighbour_exchange_and_alltoallv(comm):
    to_left = np.full((comm.rank + 1, 3), 10.0 * comm.rank)
    to_right = np.full((comm.rank + 2, 3), 10.0 * comm.rank + 1)
    from_left, from_right = exchange_with_neighbours(comm, to_left, to_right)
    if comm.rank > 0:
        assert from_left.shape == (comm.rank + 1, 3) and np.all(from_left == 10.0 * (comm.rank - 1) + 1)
    else:
        assert from_left.shape == (0, 3)
    if comm.rank < comm.size - 1:
        assert from_right.shape == (comm.rank + 2, 3) and np.all(from_right == 10.0 * (comm.rank + 1))
    else:
        assert from_right.shape == (0, 3)
    rows = np.arange(4 * comm.size, dtype=float)[:, None] + 100 * comm.rank
    dest = np.arange(4 * comm.size) % comm.size
    got = alltoallv_rows(comm, rows, dest)
    expected = np.concatenate([np.arange(comm.rank, 4 * comm.size, comm.size) + 100 * r
                               for r in range(comm.size)])
    np.testing.assert_array_equal(got[:, 0], expected)
