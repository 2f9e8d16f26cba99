"""The kernels' support radius, for the code that must not import numba
to know it (the config's checks, the case geometry)."""
from __future__ import annotations

import math

SUPPORT_FACTOR = 2.0  # support radius = 2 h for both kernels (Wendland C2, cubic spline)
# the viscous time-step limit VISCOUS_DT_FACTOR h^2/nu, multiplied by the CFL
# number like the other limits (integrate.time_step): at the default CFL of
# 0.25 it is Morris, Fox & Zhu (1997)'s dt <= 0.125 h^2/nu
VISCOUS_DT_FACTOR = 0.5


def support_layers(h_factor: float) -> int:
    """Lattice layers that cover the kernel support 2h = 2 h_factor dx (the
    1e-9 keeps an exact product such as 2 x 1.5 from rounding up)."""
    return math.ceil(SUPPORT_FACTOR * h_factor - 1e-9)
