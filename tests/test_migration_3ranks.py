"""Migration on 3 ranks (launches mpirun itself): a particle that skips a
whole strip in one step is a MigrationError raised on every rank, with the
failing rank's message; a move into the neighbouring strip is not.  The MPI
pass of run/test uses 2 ranks, where the last strip is always the
neighbour, so test_mpi_domain cannot reach this branch."""
import json
import sys

from conftest import ROOT, mpi_env, run_job

SCRIPT = r"""
import json
import numpy as np
from psph.errors import MigrationError
from psph.parallel.comm import Comm
from psph.parallel.domain import HALO_COLUMNS, StripDomain
from psph.particles import Particles
from psph.physics.neighbours import Lattice
from psph.runner import warm_up

comm = Comm()
assert comm.size == 3
warm_up(comm)  # numba's cache: rank 0 compiles first (psph.physics.warmup)

# a regular cloud on [0, 2] x [0, 0.5]; the balanced cuts give strips of
# about 2/3 m, far wider than one step's move of any particle in a run
g = (np.arange(80) + 0.5) * 0.025
x, y = (a.ravel() for a in np.meshgrid(g, g[:20]))
n = x.size
everything = Particles.from_arrays(x=x, y=y, rho=np.full(n, 1000.0), m=np.ones(n),
                                   kind=np.zeros(n, np.int8), gid=np.arange(n, dtype=np.int64))

outcome = {}  # scenario -> what happened on this rank
moved = {}
for scenario, src, new_x in (("right", 0, 2.0 - 1e-9), ("left", 2, 1e-9), ("neighbour", 0, None)):
    dom = StripDomain(comm, Lattice.covering(0.0, 2.0, 0.0, 0.5, 0.05 / HALO_COLUMNS), 0.3, 0.1)
    owned = dom.distribute(everything)
    gid = None
    if comm.rank == src:
        k = int(np.argmin(owned.gid))
        owned.x[k] = new_x if new_x is not None else dom.lattice.x0 + dom.lattice.cs * (dom.cuts[1] + 0.5)
        gid = int(owned.gid[k])
    moved[scenario] = gid = comm.mpi.bcast(gid, root=src)
    try:
        owned = dom.migrate(owned)
    except MigrationError as exc:
        outcome[scenario] = f"MigrationError: {exc}"
    else:
        total = comm.sum_int(np.array([owned.n]))[0]
        owners = comm.allgather(bool(np.any(owned.gid == gid)))
        outcome[scenario] = f"migrated, {total} of {n} particles, gid {gid} on ranks {np.flatnonzero(owners).tolist()}"
# one line from rank 0 (lines printed by several ranks can interleave)
outcomes = comm.mpi.gather(outcome, root=0)
if comm.rank == 0:
    print("RESULT " + json.dumps({"outcomes": outcomes, "moved": moved}))
"""

# A rank that missed the collective error would wait in the next collective
# for ever: this timeout turns that hang into a failure.  The run takes ~2 s
# with numba's cache warm and ~10 s cold (the warm-up compiles every kernel);
# 120 s leaves room for a loaded, shared machine.
TIMEOUT = 120


def parse(stdout: str) -> tuple[list[dict[str, str]], dict[str, int]]:
    """(each rank's outcome by scenario, the moved particle's gid by scenario)."""
    lines = [line for line in stdout.splitlines() if line.startswith("RESULT ")]
    assert len(lines) == 1, stdout
    data = json.loads(lines[0].removeprefix("RESULT "))
    return data["outcomes"], data["moved"]


def test_skipping_a_strip_is_an_error_on_every_rank_of_three():
    res = run_job(["mpirun", "-n", "3", "--oversubscribe", sys.executable, "-c", SCRIPT],
                  TIMEOUT, env=mpi_env(), cwd=str(ROOT))
    assert res.returncode == 0, res.stderr[-3000:]
    outcomes, moved = parse(res.stdout)
    assert len(outcomes) == 3
    for scenario, arrow in (("right", "rank 0 -> 2"), ("left", "rank 2 -> 0")):
        got = [o[scenario] for o in outcomes]
        # every rank raises the same error: the failing rank's, naming the particle
        assert len(set(got)) == 1, got
        text = got[0]
        assert text.startswith("MigrationError: ") and "skipped a whole strip" in text, text
        assert f"particle gid {moved[scenario]} " in text and f"({arrow})" in text, text
    # control: a move into the neighbouring strip is an ordinary migration,
    # nothing lost or duplicated, and the particle now belongs to rank 1
    got = [o["neighbour"] for o in outcomes]
    n = got[0].split(" of ")[1].split()[0]
    assert got == [f"migrated, {n} of {n} particles, gid {moved['neighbour']} on ranks [1]"] * 3, got
