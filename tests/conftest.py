"""Shared helpers for the psph tests."""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from psph.parallel.environment import set_mpi_io_defaults

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "postproc"))
set_mpi_io_defaults()  # as the CLI does, before any test imports mpi4py (MPI_Init)


def mpi_env() -> dict[str, str]:
    """Environment for launching psph (or mpirun) from a test: this process's
    (which holds the MPI and HDF5 defaults, set above) plus mpirun's as root."""
    env = dict(os.environ)
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", PYTHONUNBUFFERED="1")
    if env.get("NUMBA_CACHE_DIR"):  # the runs start in scratch folders: a relative cache would be cold
        env["NUMBA_CACHE_DIR"] = os.path.abspath(env["NUMBA_CACHE_DIR"])
    return env


def run_job(cmd: list[str], timeout: float, **kwargs) -> subprocess.CompletedProcess:
    """subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
    **kwargs), in a session of its own, so that a job that hangs (or a
    Ctrl-C of the test run) takes all of it down: mpirun puts each rank in
    a process group of its own, and killing mpirun alone left its ranks
    running (hung in a collective, using a core each) after the test had
    failed."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, **kwargs)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        kill_job(proc)
        out, err = proc.communicate()
        raise subprocess.TimeoutExpired(cmd, timeout, output=out, stderr=err) from None
    except BaseException:  # e.g. KeyboardInterrupt
        kill_job(proc)
        raise
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def kill_job(proc: subprocess.Popen) -> None:
    """SIGKILL to every process of the session ``proc`` leads (started with
    start_new_session=True): mpirun and its ranks."""
    subprocess.run(["pkill", "-KILL", "-s", str(proc.pid)], check=False)
    proc.kill()


def run_psph(args: list[str], timeout: float = 300, ranks: int = 0,
             env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m psph ARGS`` (under ``mpirun -n ranks`` when ranks > 0),
    in ``env`` (default :func:`mpi_env`), from an empty scratch folder: a run
    that was given no ``--out`` writes into that folder's ``out/CASE`` (then
    removed), never into the checkout, where a user's own run may be."""
    cmd = [sys.executable, "-m", "psph", *args]
    if ranks:
        cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", *cmd]
    with tempfile.TemporaryDirectory(prefix="psph-test-cwd-") as cwd:
        return run_job(cmd, timeout, env=env or mpi_env(), cwd=cwd)


def stderr_of(exc: subprocess.TimeoutExpired) -> str:
    """What a job that hit its timeout wrote to stderr before it was killed
    (text, bytes or None), its last 3000 characters."""
    err = exc.stderr or ""
    return (err.decode(errors="replace") if isinstance(err, bytes) else err)[-3000:]


@pytest.fixture(scope="session")
def comm():
    from psph.parallel.comm import Comm

    return Comm()


def pytest_addoption(parser):
    parser.addoption("--shard", metavar="K/N", default=None,
                     help="run only shard K (from 0) of N: whole test modules, split by their "
                          "measured cost (tests/shards.py); run/test runs 0/2 and 1/2 side by side")


def pytest_collection_modifyitems(config, items):
    spec = config.getoption("--shard")
    if spec is None:
        return
    from shards import ShardSpecError, assign, parse_shard

    try:
        k, n = parse_shard(spec)
    except ShardSpecError as exc:
        raise pytest.UsageError(str(exc)) from None
    owner = assign([item.path.name for item in items], n)
    kept, dropped = [], []
    for item in items:
        (kept if owner[item.path.name] == k else dropped).append(item)
    config.hook.pytest_deselected(items=dropped)
    items[:] = kept


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A stop signal (Ctrl-C) that arrives during an in-process psph run
    ends that run cleanly, as psph.stop does for the CLI, and the run raises
    StopRequested instead of KeyboardInterrupt; stop the session there too,
    as Ctrl-C anywhere else does."""
    yield
    from psph.errors import StopRequested

    if call.excinfo is not None and call.excinfo.errisinstance(StopRequested):
        item.session.shouldstop = str(call.excinfo.value)
