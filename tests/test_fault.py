"""An exception on one rank only brings the whole job down quickly, with a
non-zero exit and the message printed by the failing rank (no hang)."""
import subprocess
import sys
import time

from conftest import ROOT, mpi_env

SCRIPT = r"""
import time
from psph.parallel.comm import Comm, abort_on_error
comm = Comm()
with abort_on_error(comm):
    if comm.rank == 1:
        time.sleep(0.5)
        raise ZeroDivisionError("injected fault on rank 1")
    comm.barrier()   # rank 0 would wait here for ever without the abort
print("NOT REACHED", flush=True)
"""


def test_exception_on_one_rank_ends_the_job():
    t0 = time.monotonic()
    res = subprocess.run(["mpirun", "-n", "2", "--oversubscribe", sys.executable, "-c", SCRIPT],
                         capture_output=True, text=True, timeout=60, env=mpi_env(), cwd=str(ROOT))
    elapsed = time.monotonic() - t0
    assert res.returncode != 0
    assert "NOT REACHED" not in res.stdout
    assert res.stderr.count("injected fault on rank 1") >= 1
    assert "error on rank 1: ZeroDivisionError" in res.stderr
    assert elapsed < 30, elapsed


def test_bad_input_under_mpirun_is_one_clean_error():
    res = subprocess.run(["mpirun", "-n", "2", "--oversubscribe", sys.executable, "-m", "psph",
                          "dam_break", "--set", "numerics.cfl=2"],
                         capture_output=True, text=True, timeout=60, env=mpi_env(), cwd=str(ROOT))
    assert res.returncode == 2
    assert res.stderr.count("numerics.cfl = 2: must be <= 1.0") == 1, res.stderr


def test_too_many_ranks_is_a_decomposition_error():
    # a tank 0.1 m wide with 4 wall layers a side: 4 lattice columns of 0.1 m
    res = subprocess.run(["mpirun", "-n", "6", "--oversubscribe", sys.executable, "-m", "psph",
                          "hydrostatic", "--dx", "0.025", "--set", "numerics.h_factor=2",
                          "--set", "tank.width=0.1", "--set", "tank.water_width=0.1",
                          "--set", "tank.water_depth=0.1", "--quiet"],
                         capture_output=True, text=True, timeout=120, env=mpi_env(), cwd=str(ROOT))
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("6 ranks is too many") == 1, res.stderr
    assert "allow at most 4 rank(s)" in res.stderr, res.stderr


def test_warm_up_compiles_every_kernel_a_run_uses(tmp_path):
    """Numba's cache is not safe for concurrent writers, so rank 0 compiles
    every kernel before the other ranks start (psph.physics.warmup): a
    2-rank run must not compile anything after that."""
    res = subprocess.run(["mpirun", "-n", "2", "--oversubscribe", sys.executable,
                          str(ROOT / "tests" / "warmup_probe.py"), str(tmp_path)],
                         capture_output=True, text=True, timeout=600, env=mpi_env(), cwd=str(ROOT))
    assert "kernels checked" in res.stdout, res.stderr[-3000:]
    assert res.returncode == 0, res.stdout
