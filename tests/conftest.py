"""Shared helpers for the psph tests."""
from __future__ import annotations

import os
import subprocess
import sys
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
    return env


def run_psph(args: list[str], timeout: float = 300, ranks: int = 0,
             env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m psph ARGS`` (under ``mpirun -n ranks`` when ranks > 0),
    in ``env`` (default :func:`mpi_env`)."""
    cmd = [sys.executable, "-m", "psph", *args]
    if ranks:
        cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", *cmd]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env or mpi_env(),
                          cwd=str(ROOT))


def stderr_of(exc: subprocess.TimeoutExpired) -> str:
    """What a job that hit its timeout wrote to stderr before it was killed
    (bytes, or None), its last 3000 characters."""
    return (exc.stderr or b"").decode(errors="replace")[-3000:]


@pytest.fixture(scope="session")
def comm():
    from psph.parallel.comm import Comm

    return Comm()
