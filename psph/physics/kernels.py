"""Smoothing kernels in 2D, both with compact support 2h.

Kernel ids (numba-friendly integers): ``WENDLAND_C2 = 0``, ``CUBIC_SPLINE = 1``.

Wendland C2 (Wendland 1995; 2D normalisation as in Dehnen & Aly 2012, Table 1):
    W(q) = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1),            0 <= q = r/h <= 2
    dW/dr = 7/(4 pi h^3) (-5 q) (1 - q/2)^3
Cubic spline M4 (Monaghan & Lattanzio 1985), 2D normalisation 10/(7 pi h^2):
    W(q) = 10/(7 pi h^2) [1 - 3/2 q^2 + 3/4 q^3]   0 <= q < 1
                         [1/4 (2 - q)^3]          1 <= q < 2
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


WENDLAND_C2 = 0
CUBIC_SPLINE = 1
KERNEL_IDS = {"wendland": WENDLAND_C2, "cubic": CUBIC_SPLINE}


@njit(cache=True)
def kernel_w(r: float, h: float, kernel: int) -> float:
    """W(r, h) of the chosen kernel (formulas in the module docstring)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    if kernel == WENDLAND_C2:
        t = 1.0 - 0.5 * q
        return 7.0 / (4.0 * math.pi * h * h) * t * t * t * t * (2.0 * q + 1.0)
    if q < 1.0:
        return 10.0 / (7.0 * math.pi * h * h) * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    t = 2.0 - q
    return 10.0 / (7.0 * math.pi * h * h) * 0.25 * t * t * t


@njit(cache=True)
def kernel_dwdr_over_r(r: float, h: float, kernel: int) -> float:
    """(1/r) dW/dr, so that grad_i W_ij = (x_i - x_j) * this; finite at r -> 0."""
    q = r / h
    if q >= 2.0:
        return 0.0
    if kernel == WENDLAND_C2:
        t = 1.0 - 0.5 * q
        # dW/dr / r = 7/(4 pi h^3) (-5 q) t^3 / r = -35/(4 pi h^4) t^3
        return -35.0 / (4.0 * math.pi * h * h * h * h) * t * t * t
    if q < 1.0:
        # dW/dq = -3 q + 9/4 q^2 ; (dW/dr)/r = (dW/dq) / (h^2 q)
        return 10.0 / (7.0 * math.pi * h * h * h * h) * (-3.0 + 2.25 * q)
    t = 2.0 - q
    return 10.0 / (7.0 * math.pi * h * h * h * h) * (-0.75 * t * t) / q


@njit(cache=True)
def kernel_w_array(r: np.ndarray, h: float, kernel: int) -> np.ndarray:
    """Vectorised W for tests and post-processing."""
    out = np.empty_like(r)
    for i in range(r.size):
        out.flat[i] = kernel_w(r.flat[i], h, kernel)
    return out


@njit(cache=True)
def kernel_dwdr_over_r_array(r: np.ndarray, h: float, kernel: int) -> np.ndarray:
    """Vectorised (1/r) dW/dr for tests."""
    out = np.empty_like(r)
    for i in range(r.size):
        out.flat[i] = kernel_dwdr_over_r(r.flat[i], h, kernel)
    return out
