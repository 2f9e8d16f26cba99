"""The adaptive time step dt = cfl min(h/(c0 + |v|max), sqrt(h/|a|max),
h^2/(2 nu)) (DESIGN section 3; Monaghan 1992, Morris et al. 1997): each of the
three limits is the answer where it is the smallest."""
import math

import pytest

from psph.physics.integrate import time_step

CFL, H, C0 = 0.25, 0.01, 20.0


def test_acoustic_limit():
    assert time_step(CFL, H, C0, vmax=1.5, amax=0.0, nu=0.0) == CFL * H / (C0 + 1.5)


def test_force_limit():
    amax = 1e6  # sqrt(h/a) = 1e-4 s < h/c0 = 5e-4 s
    assert time_step(CFL, H, C0, vmax=0.0, amax=amax, nu=0.0) == pytest.approx(
        CFL * math.sqrt(H / amax), rel=1e-15)


def test_viscous_limit():
    """Morris, Fox & Zhu (1997): dt <= 0.125 h^2/nu, at the default CFL of 0.25."""
    nu = 1.0  # h^2/nu = 1e-4 s < h/c0
    assert time_step(0.25, H, C0, vmax=0.0, amax=1.0, nu=nu) == pytest.approx(0.125 * H * H / nu, rel=1e-15)


def test_the_smallest_limit_wins():
    limits = {"acoustic": H / C0, "force": math.sqrt(H / 1e3), "viscous": 0.5 * H * H / 1e-6}
    assert time_step(CFL, H, C0, vmax=0.0, amax=1e3, nu=1e-6) == pytest.approx(
        CFL * min(limits.values()), rel=1e-15)
