"""Exact summation: a column of float64 terms as a short list of
non-overlapping partials whose exact sum is the exact sum of the terms.

This is the first half of the algorithm behind Python's ``math.fsum``
(Shewchuk, "Adaptive precision floating-point arithmetic and fast robust
geometric predicates", Discrete Comput. Geom. 18 (1997) 305-363, the
GROW-EXPANSION step with two-sum; CPython's msum).  Each rank reduces its
own terms to partials, the ranks exchange only those, and ``math.fsum``
over all partials gives the correctly rounded sum of all the terms, the
same double whatever the number of ranks or the order of the terms (the
second half of fsum, its correct rounding, stays with math.fsum).

Two-sum of x, y with |x| >= |y|: hi = x + y (rounded), lo = y - (hi - x)
is exact, x + y = hi + lo.  A double has 2098 bits of exponent range and
53 of mantissa, and the partials are non-overlapping, so a column never
needs more than about 40 of them; MAX_PARTIALS leaves room.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

MAX_PARTIALS = 64


@njit(cache=True)
def column_partials(terms):
    """For each column j of the (n, k) float64 ``terms``: the partials of
    its sum, parts[j, :count[j]], in increasing magnitude.  A column holding
    a non-finite term gets the single partial sum(column) (inf or nan, as
    math.fsum would give)."""
    n, k = terms.shape
    parts = np.zeros((k, MAX_PARTIALS))
    count = np.zeros(k, np.int64)
    for j in range(k):
        m = 0
        finite = True
        for i in range(n):
            x = terms[i, j]
            if not math.isfinite(x):
                finite = False
                break
            t = 0
            for q in range(m):
                y = parts[j, q]
                if abs(x) < abs(y):
                    x, y = y, x
                hi = x + y
                lo = y - (hi - x)
                if lo != 0.0:
                    parts[j, t] = lo
                    t += 1
                x = hi
            parts[j, t] = x
            m = t + 1
        if not finite:
            parts[j, 0] = np.sum(terms[:, j])
            m = 1
        count[j] = m
    return parts, count
