"""Jittered particle clouds and their one-rank neighbour views (the fluid
and body kernel tests)."""
import numpy as np
from mpi4py import MPI

from psph.parallel.comm import Comm
from psph.parallel.domain import StripDomain
from psph.particles import Particles
from psph.physics.fluid import eos_pressure
from psph.physics.neighbours import Lattice


def cloud(seed, n_side=14, dx=0.01):
    """A jittered n_side^2 lattice of fluid particles, density noise 1%, random velocities."""
    rng = np.random.default_rng(seed)
    g = (np.arange(n_side) + 0.5) * dx
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    x = x + rng.uniform(-0.2, 0.2, x.size) * dx
    y = y + rng.uniform(-0.2, 0.2, y.size) * dx
    n = x.size
    rho = 1000.0 * (1 + rng.uniform(-0.01, 0.01, n))
    parts = Particles.from_arrays(x=x, y=y, vx=rng.normal(0, 0.1, n), vy=rng.normal(0, 0.1, n),
                                  rho=rho, m=rho * dx * dx, kind=np.zeros(n, np.int8),
                                  gid=rng.permutation(n).astype(np.int64))
    return parts, dx


def cloud_view(seed, wall_fraction=0.0, boundary_kind=1):
    """(owned, view with Tait pressures for c0 = 30 m/s, h) of a jittered
    cloud; a random ``wall_fraction`` of its particles are boundary particles
    of ``boundary_kind`` (1 wall, 2 body)."""
    parts, dx = cloud(seed)
    parts.kind[np.random.default_rng(seed).random(parts.n) < wall_fraction] = boundary_kind
    h = 1.5 * dx
    lat = Lattice.covering(-dx, 15 * dx, -dx, 15 * dx, 2 * h)
    dom = StripDomain(Comm(MPI.COMM_SELF), lat, 0.3, 0.1)
    owned = dom.distribute(parts)
    view = dom.build_view(owned, owned.vx, owned.vy, owned.rho)
    eos_pressure(view.rho, view.kind, 1000.0, 30.0**2 * 1000 / 7, 7.0, view.p)
    return owned, view, h
