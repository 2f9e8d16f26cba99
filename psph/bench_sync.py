"""How much a 2-rank step loses to the two ranks' fluid passes differing.

    mpirun -n 2 python -m psph.bench_sync [--dx 0.00073] [--steps 300]
    mpirun -n 2 --bind-to none python -m psph.bench_sync --cores 1 0

Runs the dam break and times every call of the fluid pass on each rank (by
wrapping the solver's reference to the kernel; nothing else changes).  The
ranks meet at a collective after each pass, so the slower one sets the
pace; per step the loss is max(t_0, t_1) - (t_0 + t_1)/2.  It is split into
the part a fixed difference between the ranks explains, |sum t_0 - sum
t_1|/2 (a load imbalance, or one core slower than the other), and the rest,
which comes from the ranks taking turns at being slower from step to step.
``--cores`` pins rank r to core cores[r] (with ``mpirun --bind-to none``),
to see whether a slower rank stays slower on the other core.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from psph.parallel.environment import set_mpi_io_defaults

_SKIP = 5  # first calls left out (initialisation, first-touch of memory)


def _timed_fluid_pass(record: list[float]):
    import psph.solver as solver

    kernel = solver.fluid_rates

    def timed(*args):
        t0 = time.perf_counter()
        result = kernel(*args)
        record.append(time.perf_counter() - t0)
        return result
    return timed


def report(per_rank: list[list[float]]) -> str:
    """The loss decomposition of the per-call times of the ranks."""
    t = np.array([r[_SKIP:] for r in per_rank])
    mean = t.mean(axis=0)
    loss = float(np.sum(t.max(axis=0) - mean))
    fixed = float((t.sum(axis=1).max() - t.sum(axis=1).min()) / 2.0)
    lines = [f"rank {r}: fluid pass {t[r].sum():.3f} s over {t.shape[1]} calls, "
             f"{t[r].mean() * 1e3:.2f} +- {t[r].std() * 1e3:.2f} ms per call" for r in range(len(t))]
    lines.append(f"slowest rank per call: rank 0 in {int(np.sum(t[0] >= t.max(axis=0)))} "
                 f"of {t.shape[1]}")
    lines.append(f"waiting behind the slower pass: {loss:.3f} s in all ({loss / mean.sum():.1%} "
                 f"of the pass), of it {fixed:.3f} s from a fixed difference, {loss - fixed:.3f} s "
                 f"from step-to-step turns")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    from psph.bench import refuse_bad_input, run_dam_break
    from psph.parallel.comm import Comm

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dx", type=float, default=0.00073, help="particle spacing [m] (92k particles)")
    ap.add_argument("--steps", type=int, default=300, help="time steps")
    ap.add_argument("--cores", type=int, nargs="+", help="core of each rank")
    args = ap.parse_args(argv)
    import psph.solver as solver

    record: list[float] = []
    solver.fluid_rates = _timed_fluid_pass(record)
    comm = refuse_bad_input("psph.bench_sync", Comm)  # MPI's world not the launcher's
    if args.cores:
        os.sched_setaffinity(0, {args.cores[comm.rank % len(args.cores)]})
    # the same check on every rank; rank 0 reports it (a bad --dx, too many ranks)
    summary = refuse_bad_input("psph.bench_sync", lambda: run_dam_break(comm, args.dx, args.steps),
                               report=comm.rank == 0)
    per_rank = comm.allgather(record)
    if comm.rank == 0:
        cores = f", ranks on cores {args.cores}" if args.cores else ""
        print(f"{comm.size} ranks, {summary.n_particles} particles, {summary.steps} steps, "
              f"loop {summary.timings['loop']:.2f} s{cores}")
        print(report(per_rank))


if __name__ == "__main__":
    set_mpi_io_defaults()  # before mpi4py's import (MPI_Init)
    main()
