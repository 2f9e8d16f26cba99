"""Exact partials of column sums (psph.physics.summation) against exact
rational arithmetic and math.fsum."""
import math
from fractions import Fraction

import numpy as np
import pytest

from psph.physics.summation import column_partials


def hard_terms(seed, n=3000, k=3):
    """Terms over 40 decades with heavy cancellation."""
    rng = np.random.default_rng(seed)
    t = rng.normal(size=(n, k)) * 10.0 ** rng.integers(-20, 20, size=(n, k))
    return np.concatenate([t, -t[: n // 2] * (1 + 1e-12)])  # near-cancelling pairs


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_partials_hold_the_exact_sum(seed):
    terms = hard_terms(seed)
    parts, count = column_partials(terms)
    for j in range(terms.shape[1]):
        p = parts[j, :count[j]]
        assert sum(map(Fraction, p)) == sum(map(Fraction, terms[:, j]))
        assert np.all(np.diff(np.abs(p[p != 0])) > 0)  # non-overlapping, increasing
        assert math.fsum(p) == math.fsum(terms[:, j])


def test_partials_of_split_columns_give_fsum_of_the_whole():
    """What Comm.exact_sums relies on: fsum over the partials of any split
    equals fsum over all the terms, bit for bit."""
    terms = hard_terms(5)
    rng = np.random.default_rng(6)
    for pieces in (2, 3, 7):
        owner = rng.integers(0, pieces, terms.shape[0])
        for j in range(terms.shape[1]):
            collected = []
            for r in range(pieces):
                parts, count = column_partials(np.ascontiguousarray(terms[owner == r]))
                collected += parts[j, :count[j]].tolist()
            assert math.fsum(collected) == math.fsum(terms[:, j])


def test_empty_and_non_finite_columns():
    parts, count = column_partials(np.empty((0, 2)))
    assert list(count) == [0, 0]
    t = np.array([[1.0, 1.0, 1.0], [np.inf, np.nan, np.inf], [2.0, 2.0, -np.inf]])
    parts, count = column_partials(t)
    assert list(count) == [1, 1, 1]
    assert parts[0, 0] == np.inf and math.isnan(parts[1, 0]) and math.isnan(parts[2, 0])
