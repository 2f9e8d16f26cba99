"""Process-environment defaults that MPI and parallel HDF5 read at start-up.

Call :func:`set_mpi_io_defaults` before ``mpi4py.MPI`` is first imported
(its import runs MPI_Init, which reads the ``OMPI_MCA_*`` variables).  This
module does not import mpi4py.  A value the user set is kept.
"""
from __future__ import annotations

import os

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
