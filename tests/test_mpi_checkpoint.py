"""MPI: a checkpoint written by ranks of which one holds no particles reads
back on the same ranks as exactly the original particles (mpirun -n 2)."""
from pathlib import Path

import numpy as np
import pytest

from psph.config import build_config
from psph import cases
from psph.io.checkpoint import list_checkpoints
from psph.parallel.domain import StripDomain
from psph.particles import ALL_FIELDS, Particles
from psph.physics.body import BodyState
from psph.physics.neighbours import Lattice
from psph.restart import Schedule, Snapshot, load, save_checkpoint

pytestmark = pytest.mark.mpi(min_size=2)


def cloud(n=400, seed=3):
    rng = np.random.default_rng(seed)
    arrays = {f: rng.normal(size=n) for f in ("vx", "vy", "p", "ax", "ay", "drho", "bx", "by")}
    return Particles.from_arrays(x=rng.uniform(0, 0.4, n), y=rng.uniform(0, 1.0, n),
                                 rho=rng.uniform(990, 1010, n), m=rng.uniform(1, 2, n),
                                 kind=rng.integers(0, 3, n).astype(np.int8),
                                 body=rng.integers(-1, 1, n).astype(np.int8),
                                 gid=rng.permutation(n).astype(np.int64), **arrays)


def test_checkpoint_round_trip_with_an_empty_rank(comm, tmp_path_factory):
    everything = cloud()
    mine = everything if comm.rank == 0 else Particles.empty()  # rank 1 holds nothing
    bodies = [BodyState(x=0.1, y=0.2, theta=-0.3, vx=1e-3, omega=2e-3, fx=5.0, torque=-1.0)]
    out = comm.bcast(str(tmp_path_factory.mktemp("ckpt")) if comm.rank == 0 else None)
    cfg = build_config({"case": "hydrostatic"}, cases.names())
    snap = Snapshot(mine, t=0.125, step=7, dt=3e-4, bodies=bodies)
    schedule = Schedule(run_id="r", frame=2, last_frame_step=5, series_lengths={"diagnostics/time": 3})
    save_checkpoint(Path(out), comm, snap, schedule, cfg, everything.n)
    path = list_checkpoints(f"{out}/checkpoints")[-1]
    got, sched, attrs = load(path, comm, everything.n)
    assert (got.t, got.step, got.dt) == (0.125, 7, 3e-4)
    assert got.bodies == bodies and sched.frame == 2 and sched.last_frame_step == 5
    assert sched.series_lengths == {"diagnostics/time": 3} and attrs["n_ranks"] == comm.size
    # each rank holds a gid slab; together they are the original particles, every field exact
    dom = StripDomain(comm, Lattice.covering(0.0, 0.4, 0.0, 1.0, 0.05), 0.35, 0.1)
    owned = dom.adopt(got.owned)
    rows = np.concatenate(comm.allgather(np.stack([getattr(owned, f).astype(float)
                                                   for f in ALL_FIELDS], axis=1)))
    rows = rows[np.argsort(rows[:, ALL_FIELDS.index("gid")])]
    order = np.argsort(everything.gid)
    for c, f in enumerate(ALL_FIELDS):
        assert np.array_equal(rows[:, c], getattr(everything, f)[order].astype(float)), f


def test_adopting_slabs_balances_the_cuts_as_the_initial_distribution_does(comm):
    """adopt (a restart's redistribution of gid slabs) cuts the strips from
    the particles' global column weights: the cuts of distributing the whole
    cloud, not the starting equal-width ones (a restart once ran unbalanced
    until the first rebalance check)."""
    rng = np.random.default_rng(5)
    n = 600
    x = 0.4 * rng.random(n) ** 3  # crowded at the left: the balanced cut is far left of the middle
    everything = Particles.from_arrays(x=x, y=rng.uniform(0, 1.0, n), kind=np.zeros(n, np.int8),
                                       gid=np.arange(n, dtype=np.int64))
    lattice = Lattice.covering(0.0, 0.4, 0.0, 1.0, 0.02)
    slab = everything.take(np.arange(n) % comm.size == comm.rank)  # as a checkpoint is read
    dom = StripDomain(comm, lattice, 0.35, 0.1)
    equal_width = dom.cuts.copy()
    owned = dom.adopt(slab)
    reference = StripDomain(comm, lattice, 0.35, 0.1)
    reference.distribute(everything)
    assert np.array_equal(dom.cuts, reference.cuts) and not np.array_equal(dom.cuts, equal_width)
    assert comm.sum_int(np.array([owned.n]))[0] == n
