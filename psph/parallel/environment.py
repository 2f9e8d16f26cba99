"""The process environment: defaults that MPI and parallel HDF5 read at
start-up, and the launcher's process count.

Call :func:`set_mpi_io_defaults` before ``mpi4py.MPI`` is first imported
(its import runs MPI_Init, which reads the ``OMPI_MCA_*`` variables); a
value the user set is kept.  :func:`check_world_size` compares MPI's world
with what the launcher started.  This module does not import mpi4py.
"""
from __future__ import annotations

import os
from collections.abc import Mapping

from psph.errors import LaunchError

DEFAULTS = {
    # HDF5's own file locks are refused by some file systems and add nothing
    # here: one job owns its output folder (psph.folders.lock_output_folder).
    "HDF5_USE_FILE_LOCKING": "FALSE",
    # Open MPI's OMPIO opens a shared-file-pointer component with every file.
    # Its "sm" one takes a named POSIX semaphore, /dev/shm/sem.OMPIO_<file
    # name> (the base name only), around the open; a rank killed while holding
    # it (SIGKILL, the OOM killer) leaves it taken, and every later open of a
    # file of that name on the node then waits forever (seen: a restart after
    # a SIGKILL inside a checkpoint write hung in sem_wait).  psph never uses
    # shared file pointers, so leave that component out.
    "OMPI_MCA_sharedfp": "^sm",
}


def set_mpi_io_defaults() -> None:
    """Put :data:`DEFAULTS` into ``os.environ`` where not already set."""
    for key, value in DEFAULTS.items():
        os.environ.setdefault(key, value)


# The number of processes the launcher started, as each launcher tells its
# processes: Open MPI's mpirun, then the PMI of MPICH's and Intel MPI's
# (Hydra) and of Slurm's srun.
LAUNCHER_SIZE_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE")


def launcher_world_size(environ: Mapping[str, str] = os.environ) -> tuple[str, int] | None:
    """(variable, number of processes) the launcher says it started, or None
    when no launcher (or one not listed) started this process."""
    for name in LAUNCHER_SIZE_VARIABLES:
        text = environ.get(name, "").strip()
        if text.isdigit():
            return name, int(text)
    return None


def check_world_size(mpi_size: int, mpi_library: str,
                     environ: Mapping[str, str] = os.environ) -> None:
    """Refuse a launch in which MPI's world is not the launcher's.

    mpi4py built against another MPI than the launcher's (an MPICH wheel
    under Open MPI's mpirun, say) starts each process as a one-process
    world of its own: ``mpirun -n 2`` would run the whole case twice, both
    copies as rank 0 into the same output folder.  Every process sees the
    same mismatch, so every one raises this and none waits for another.

    Raises
    ------
    LaunchError
        The launcher's count (:func:`launcher_world_size`) and ``mpi_size``
        differ.
    """
    launched = launcher_world_size(environ)
    if launched is None or launched[1] == mpi_size:
        return
    name, count = launched
    raise LaunchError(
        f"the launcher started {count} processes ({name}={count}) but MPI sees {mpi_size}: "
        f"mpi4py is built against another MPI than this launcher's (mpi4py's MPI: "
        f"{_first_line(mpi_library)}); "
        f"use that MPI's own mpirun, or rebuild mpi4py against this one (run/setup builds it "
        f"against Debian's Open MPI)")


def _first_line(text: str) -> str:
    # Open MPI's MPI_Get_library_version string ends in its C string's NUL
    lines = [line.strip() for line in text.replace("\x00", "").splitlines() if line.strip()]
    return lines[0] if lines else "unknown"
