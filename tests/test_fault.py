"""An exception on one rank only brings the whole job down quickly, with a
non-zero exit and the message printed by the failing rank (no hang)."""
import subprocess
import sys

import pytest

from conftest import ROOT, mpi_env, run_job, stderr_of

SCRIPT = r"""
import time
from psph.parallel.comm import Comm, abort_on_error
comm = Comm()
try:
    with abort_on_error(comm):
        if comm.rank == 1:
            time.sleep(0.5)
            raise ZeroDivisionError("injected fault on rank 1")
        comm.barrier()   # rank 0 would wait here for ever without the abort
except ZeroDivisionError:
    # only reached if abort_on_error let the error through: a failing rank
    # that lingers (e.g. in a finally block) must not keep the job alive
    time.sleep(5 * 60)  # longer than the timeout below, yet bounded if the job is orphaned
print("NOT REACHED", flush=True)
"""


# Without the abort, rank 0 waits in the barrier for ever: the timeout is
# what detects that hang (the job's duration is not asserted; timing belongs
# to the benchmarks).  The job takes ~1 s (the 0.5 s sleep, the start of two
# interpreters and the import of mpi4py); 60 s leaves ample room for a
# loaded, shared machine and still ends a hang.
NO_HANG_TIMEOUT = 60


def test_exception_on_one_rank_ends_the_job():
    try:
        res = run_job(["mpirun", "-n", "2", "--oversubscribe", sys.executable, "-c", SCRIPT],
                      NO_HANG_TIMEOUT, env=mpi_env(), cwd=str(ROOT))
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"the job hung: still running after {exc.timeout} s\n{stderr_of(exc)}")
    assert res.returncode != 0
    assert "NOT REACHED" not in res.stdout
    assert res.stderr.count("injected fault on rank 1") >= 1
    assert "error on rank 1: ZeroDivisionError" in res.stderr


def test_a_hung_job_is_killed_with_all_its_ranks():
    """The tests' no-hang timeout (conftest.run_job) ends the whole job:
    mpirun puts each rank in a process group of its own, so killing mpirun
    alone once left hung ranks running after the test had failed."""
    marker = "psph-test-hung-job-marker"
    cmd = ["mpirun", "-n", "2", "--oversubscribe", sys.executable, "-c",
           f"import time; time.sleep(600)  # {marker}"]
    with pytest.raises(subprocess.TimeoutExpired):
        run_job(cmd, 5, env=mpi_env(), cwd=str(ROOT))
    left = subprocess.run(["pgrep", "-f", marker], capture_output=True, text=True).stdout.split()
    assert left == [], f"processes of the job still running: {left}"


def test_bad_input_under_mpirun_is_one_clean_error(tmp_path):
    # no --out: run from tmp_path, so that a run which went ahead anyway
    # would write into tmp_path/out, not into the checkout
    res = run_job(["mpirun", "-n", "2", "--oversubscribe", sys.executable, "-m", "psph",
                   "dam_break", "--set", "numerics.cfl=2"], 60, env=mpi_env(), cwd=str(tmp_path))
    assert res.returncode == 2
    assert res.stderr.count("numerics.cfl = 2: must be <= 1.0") == 1, res.stderr


def test_too_many_ranks_is_a_decomposition_error(tmp_path):
    # a tank 0.1 m wide with 4 wall layers a side: 4 lattice columns of 0.1 m
    res = run_job(["mpirun", "-n", "6", "--oversubscribe", sys.executable, "-m", "psph",
                   "hydrostatic", "--dx", "0.025", "--set", "numerics.h_factor=2",
                   "--set", "tank.width=0.1", "--set", "tank.water_width=0.1",
                   "--set", "tank.water_depth=0.1", "--quiet", "--out", str(tmp_path)],
                  120, env=mpi_env(), cwd=str(ROOT))
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("6 ranks is too many") == 1, res.stderr
    assert "allow at most 4 rank(s)" in res.stderr, res.stderr


def test_warm_up_compiles_every_kernel_a_run_uses(tmp_path):
    """Numba's cache is not safe for concurrent writers, so rank 0 compiles
    every kernel before the other ranks start (psph.physics.warmup): a
    2-rank run must not compile anything after that."""
    res = run_job(["mpirun", "-n", "2", "--oversubscribe", sys.executable,
                   str(ROOT / "tests" / "warmup_probe.py"), str(tmp_path)], 600, env=mpi_env(), cwd=str(ROOT))
    assert "kernels checked" in res.stdout, res.stderr[-3000:]
    assert res.returncode == 0, res.stdout


CLOSED_STDOUT = "psph: standard output was closed (a broken pipe, e.g. '| head') on rank 0: the run stops"


def test_closed_stdout_before_the_run_stops_it_in_one_line(tmp_path):
    """``python -m psph CASE | head -1``: the config echo meets a closed pipe."""
    proc = subprocess.Popen([sys.executable, "-m", "psph", "hydrostatic", "--max-steps", "3",
                             "--out", str(tmp_path)], cwd=str(ROOT), env=mpi_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()  # the reader is gone before the first line
    stderr = proc.stderr.read()
    assert proc.wait(timeout=120) == 1
    assert stderr.strip() == CLOSED_STDOUT


def test_closed_stdout_during_the_run_stops_it_in_one_line():
    """Inside the run (a progress line), through abort_on_error."""
    code = ("from psph.parallel.comm import Comm, abort_on_error\n"
            "with abort_on_error(Comm()):\n"
            "    raise BrokenPipeError(32, 'Broken pipe')\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=mpi_env())
    assert res.returncode == 1 and res.stderr.strip() == CLOSED_STDOUT


def test_a_full_disk_is_one_error_line_and_exit_1(tmp_path):
    """The result file's writes fail (it is /dev/full): the one line naming
    an operating-system error, exit 1.  It once went on into h5py's
    tracebacks at exit and a segfault in HDF5's close at MPI_Finalize
    (exit 139).  (Open MPI's I/O layer adds its own line on the write.)"""
    (tmp_path / "result.h5").symlink_to("/dev/full")
    res = subprocess.run([sys.executable, "-m", "psph", "hydrostatic", "--max-steps", "5", "--quiet",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=120,
                         env=mpi_env(), cwd=str(tmp_path))
    assert res.returncode == 1, res.stderr[-3000:]
    assert res.stderr.count("psph: error on rank 0: an operating-system error") == 1, res.stderr
    assert "Traceback" not in res.stderr and "Exception ignored" not in res.stderr, res.stderr
