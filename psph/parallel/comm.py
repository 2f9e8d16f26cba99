"""Communicator wrapper: reductions, exact sums and clean failure.

Reductions that feed back into the dynamics must not depend on the number
or order of ranks (DESIGN section 6):
- min / max are exact in any order;
- sums use :meth:`Comm.exact_sums`: every rank turns its per-particle terms
  into the exact partials of their sum, the partials are gathered and added
  with :func:`math.fsum` (correctly rounded, hence independent of the order
  of the terms and of how they were split over ranks).
"""
from __future__ import annotations

import math
import os
import sys
import traceback
from contextlib import contextmanager
from typing import Callable, Iterator, TypeVar

import numpy as np
from mpi4py import MPI

from psph.errors import PsphError
from psph.parallel.environment import check_world_size
from psph.physics.summation import column_partials

T = TypeVar("T")


class Comm:
    """A thin wrapper of an mpi4py intracommunicator.

    Without ``mpi_comm``, MPI's world, once checked against the number of
    processes the launcher started (LaunchError: see
    :func:`psph.parallel.environment.check_world_size`)."""

    def __init__(self, mpi_comm: MPI.Intracomm | None = None) -> None:
        self.mpi = mpi_comm if mpi_comm is not None else MPI.COMM_WORLD
        self.rank: int = self.mpi.Get_rank()
        self.size: int = self.mpi.Get_size()
        if mpi_comm is None:
            check_world_size(self.size, MPI.Get_library_version())
        self.left: int = self.rank - 1 if self.rank > 0 else MPI.PROC_NULL
        self.right: int = self.rank + 1 if self.rank < self.size - 1 else MPI.PROC_NULL

    # ------------------------------------------------------------ reductions
    def min(self, values: np.ndarray | float) -> np.ndarray:
        """Element-wise global minimum of a float64 array (exact)."""
        send = np.ascontiguousarray(np.atleast_1d(values), dtype=np.float64)
        recv = np.empty_like(send)
        self.mpi.Allreduce(send, recv, op=MPI.MIN)
        return recv

    def max(self, values: np.ndarray | float) -> np.ndarray:
        """Element-wise global maximum of a float64 array (exact)."""
        send = np.ascontiguousarray(np.atleast_1d(values), dtype=np.float64)
        recv = np.empty_like(send)
        self.mpi.Allreduce(send, recv, op=MPI.MAX)
        return recv

    def sum_int(self, values: np.ndarray) -> np.ndarray:
        """Element-wise global sum of an int64 array (exact)."""
        send = np.ascontiguousarray(values, dtype=np.int64)
        recv = np.empty_like(send)
        self.mpi.Allreduce(send, recv, op=MPI.SUM)
        return recv

    def any(self, flag: bool) -> bool:
        """True on every rank if ``flag`` is true on any rank."""
        return bool(self.max(1.0 if flag else 0.0)[0] > 0.0)

    def gatherv_rows(self, rows: np.ndarray) -> np.ndarray:
        """All ranks' rows of a 2D float64 array, concatenated in rank order."""
        rows = np.ascontiguousarray(rows, dtype=np.float64)
        ncol = rows.shape[1]
        counts = np.empty(self.size, dtype=np.int64)
        self.mpi.Allgather(np.array([rows.shape[0]], dtype=np.int64), counts)
        counts *= ncol
        out = np.empty((int(counts.sum()) // max(ncol, 1), ncol))
        displs = np.concatenate([[0], np.cumsum(counts)[:-1]])
        self.mpi.Allgatherv(rows, [out, counts, displs, MPI.DOUBLE])
        return out

    def exact_sums(self, terms: np.ndarray) -> np.ndarray:
        """Column sums of the (n_local, k) terms of all ranks, each correctly
        rounded (math.fsum), so independent of the rank count and order.

        Each rank reduces its terms to the exact partials of its column sums
        (psph.physics.summation, a few doubles per column) and only those
        travel; math.fsum over everyone's partials is the correctly rounded
        sum of all the terms, the double that fsum over all of them gives."""
        terms = np.asarray(terms, dtype=np.float64)
        if terms.ndim == 1:
            terms = terms[:, None]
        k = terms.shape[1]
        parts, count = column_partials(np.ascontiguousarray(terms))
        used = np.arange(parts.shape[1]) < count[:, None]  # column j's first count[j] partials
        mine = np.stack([np.repeat(np.arange(k, dtype=np.float64), count), parts[used]], axis=1)
        everything = self.gatherv_rows(mine)  # rows (column, partial)
        column = everything[:, 0]
        return np.array([math.fsum(everything[column == j, 1].tolist()) for j in range(k)])

    # --------------------------------------------------------- small objects
    def allgather(self, obj: T) -> list[T]:
        return self.mpi.allgather(obj)

    def bcast(self, obj: T, root: int = 0) -> T:
        return self.mpi.bcast(obj, root=root)

    def ranks_on_this_node(self) -> int:
        """How many ranks share this rank's node (its shared memory)."""
        node = self.mpi.Split_type(MPI.COMM_TYPE_SHARED)
        try:
            return node.Get_size()
        finally:
            node.Free()

    def barrier(self) -> None:
        self.mpi.Barrier()

    # ------------------------------------------------------------ failure
    def agree(self, fn: Callable[[], T]) -> T:
        """Run ``fn`` on every rank; if it raises a PsphError on any rank,
        raise the same error (the lowest failing rank's) on every rank.

        For set-up steps that may fail on some ranks only (reading a file,
        a decomposition check): no rank is left waiting in a collective.
        """
        result: T | None = None
        failure: tuple[str, str] | None = None
        try:
            result = fn()
        except PsphError as exc:
            failure = (type(exc).__name__, str(exc))
        failures = self.allgather(failure)
        for rank_failure in failures:
            if rank_failure is not None:
                raise _rebuild_error(*rank_failure)
        return result  # type: ignore[return-value]

    def finalize(self) -> None:
        """MPI_Finalize now (collective), rather than in mpi4py's exit hook:
        that hook runs after Python has put the default signal actions back,
        so a stop signal during it would kill a job that has finished."""
        if not MPI.Is_finalized():
            MPI.Finalize()

    def abort(self, code: int) -> None:
        """Bring every rank down (MPI_Abort); a one-rank run exits at once
        (os._exit).  An exit through Python would leave HDF5 to close the
        open files at MPI_Finalize, and after a failed write (a full disk)
        HDF5 crashes there: a segfault, exit 139, under a stack of h5py
        tracebacks, instead of the one line already printed."""
        sys.stdout.flush()
        sys.stderr.flush()
        if self.size > 1:
            self.mpi.Abort(code)
        os._exit(code)


def _rebuild_error(type_name: str, message: str) -> PsphError:
    import psph.errors as errors

    cls = getattr(errors, type_name, PsphError)
    if not (isinstance(cls, type) and issubclass(cls, PsphError)):
        cls = PsphError
    return cls(message)


@contextmanager
def abort_on_error(comm: Comm, prefix: str = "psph") -> Iterator[None]:
    """Turn an exception on one rank into a clean end of the whole job.

    A PsphError raised collectively (on every rank: the caller's contract,
    e.g. through :meth:`Comm.agree`) is re-raised for the CLI to report.
    Anything else escaping here is rank-local: it is printed once, by the
    rank that failed, and the job is aborted so that no rank hangs.
    """
    try:
        yield
    except (PsphError, KeyboardInterrupt, SystemExit):
        raise
    except BrokenPipeError:
        stop_on_closed_stdout(comm, prefix)
    except (OSError, MemoryError) as exc:  # the machine's limits, not a bug: no traceback
        what = ("out of memory" if isinstance(exc, MemoryError) else
                "an operating-system error (a full disk, a quota, permissions, a lost file system?)")
        sys.stderr.write(f"{prefix}: error on rank {comm.rank}: {what}: {type(exc).__name__}: {exc}\n")
        comm.abort(1)
    except BaseException as exc:  # noqa: BLE001 - any failure must end the job
        sys.stderr.write(f"{prefix}: error on rank {comm.rank}: {type(exc).__name__}: {exc}\n")
        traceback.print_exc(file=sys.stderr)
        comm.abort(1)


def stop_on_closed_stdout(comm: Comm, prefix: str = "psph") -> None:
    """Standard output was closed under the run (``... | head``): say so on
    stderr and end the whole job with exit code 1.  Output still buffered
    for the closed pipe goes to /dev/null, so the exit itself cannot fail
    on it again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    sys.stderr.write(f"{prefix}: standard output was closed (a broken pipe, e.g. '| head') on rank "
                     f"{comm.rank}: the run stops\n")
    comm.abort(1)
