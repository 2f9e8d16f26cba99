"""Benchmark: the dam break at a given dx for a fixed number of steps.

    python -m psph.bench --dx 0.00146 --steps 200 --ranks 1 2

For each rank count it launches ``mpirun -n R python -m psph.bench --worker``
once with a fresh numba cache directory (that run pays the compile time),
then ``--repeat`` more times from the cache, the rank counts interleaved so
that a slow spell of the (shared) machine affects all of them; the median
cached run is reported, with the fastest in brackets.  Reported per rank count:
particles, steps, microseconds per particle-step (wall time of the time
loop's steps, without the frames written before and after them, x ranks /
(particles x steps), i.e. core-microseconds; for one rank the plain us per
particle-step), speed-up and parallel efficiency against one
rank, the halo/migration share of the loop, peak resident memory per rank,
and the compile time against the cached start.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Sequence, TypeVar

from psph.parallel.environment import set_mpi_io_defaults

if TYPE_CHECKING:  # the heavy imports stay out of the launcher
    from psph.config import Config
    from psph.parallel.comm import Comm
    from psph.runner import RunSummary

T = TypeVar("T")
PROG = "psph.bench"
WORKER_ERROR = f"{PROG}: error: "  # how a worker reports a refused run, one line


def bench_config(dx: float, steps: int, overrides: Sequence[str] = ()) -> Config:
    """The benchmarked run's configuration: the dam break at ``dx`` for
    ``steps`` steps with (almost) no output, and the ``--set`` overrides."""
    from psph.cli_config import config_from_args
    from psph.__main__ import make_parser

    cli = make_parser().parse_args(["dam_break", "--dx", str(dx), "--max-steps", str(steps),
                                    "--end-time", "100", "--set", "output.interval=1000",
                                    "--set", "output.diagnostics_every=100000"]
                                   + _set_args(list(overrides)))
    return config_from_args(cli)


def run_dam_break(comm: Comm, dx: float, steps: int,
                  overrides: Sequence[str] = ()) -> RunSummary:
    """The benchmarked run (:func:`bench_config`) in a temporary folder
    removed afterwards.  Returns the run's RunSummary."""
    from psph.runner import run_case

    cfg = bench_config(dx, steps, overrides)
    tmp = tempfile.mkdtemp() if comm.rank == 0 else None
    out = Path(comm.bcast(tmp))  # one output folder for all ranks
    try:  # a run refused on every rank (too many ranks) raises here: no folder left behind
        s = run_case(cfg, comm, out, quiet=True)
        comm.barrier()
    finally:
        if comm.rank == 0:
            shutil.rmtree(out, ignore_errors=True)
    return s


def refuse_bad_input(prog: str, check: Callable[[], T], report: bool = True) -> T:
    """``check()``; a PsphError from it (a bad --dx or --set, say) is one
    line on stderr (if ``report``: on one rank of several that all raise it)
    and its exit code (2 for bad input), as in ``python -m psph``."""
    from psph.config import printable
    from psph.errors import PsphError

    try:
        return check()
    except PsphError as exc:
        if report:
            sys.stderr.write(f"{prog}: error: {printable(str(exc))}\n")
        raise SystemExit(exc.exit_code) from None


def _worker(args: argparse.Namespace) -> None:
    from psph.parallel.comm import Comm

    comm = refuse_bad_input(PROG, Comm)  # MPI's world not the launcher's (every process)
    # raised on every rank (say too many ranks for the strips): reported once
    s = refuse_bad_input(PROG, lambda: run_dam_break(comm, args.dx, args.steps, args.set),
                         report=comm.rank == 0)
    rss = comm.allgather(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
    halo = comm.allgather(s.timings.get("domain_halo", 0.0) + s.timings.get("domain_migrate", 0.0))
    if comm.rank == 0:
        print("BENCH " + json.dumps({"ranks": comm.size, "n": s.n_particles, "steps": s.steps,
                                     "loop_s": s.timings["loop"], "compile_s": s.compile_seconds,
                                     "comm_s": max(halo), "rss_mib": rss}), flush=True)


def _set_args(overrides: list[str]) -> list[str]:
    """``--set`` arguments for the worker."""
    return [a for s in overrides for a in ("--set", s)]


def _bench_result(stdout: str) -> dict | None:
    """The worker's BENCH record, if it printed one."""
    for line in stdout.splitlines():
        if line.startswith("BENCH "):
            return json.loads(line[6:])
    return None


def _launch(ranks: int, dx: float, steps: int, cache: str, overrides: list[str]) -> dict:
    # each worker sets the MPI and HDF5 defaults itself (psph.parallel.environment)
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, OMPI_ALLOW_RUN_AS_ROOT="1",
               OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", "--bind-to", "core" if ranks <= os.cpu_count() else "none",
           sys.executable, "-m", "psph.bench", "--worker", "--dx", str(dx), "--steps", str(steps)]
    cmd += _set_args(overrides)
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    result = _bench_result(out.stdout)
    if result is not None:
        return result
    refused = [line for line in out.stderr.splitlines() if line.startswith(WORKER_ERROR)]
    if refused:  # psph refused the run: its one line, not the whole output
        sys.stderr.write(refused[0] + "\n")
        raise SystemExit(out.returncode or 1)
    raise SystemExit(f"benchmark run failed:\n{out.stdout}\n{out.stderr}")


def _launch_pair(dx: float, steps: int, cache: str, overrides: list[str]) -> list[dict]:
    """Two independent one-rank runs at the same time, one per core: what the
    machine's shared resources (memory bandwidth, caches, the hypervisor)
    leave of two cores' throughput, whatever the code's communication."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    cmd = [sys.executable, "-m", "psph.bench", "--worker", "--dx", str(dx), "--steps", str(steps)]
    cmd += _set_args(overrides)
    procs = [subprocess.Popen(["taskset", "-c", str(core)] + cmd, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=env) for core in (0, 1)]
    runs = []
    for proc in procs:
        out, err = proc.communicate()
        result = _bench_result(out)
        if proc.returncode or result is None:
            raise SystemExit(f"benchmark pair run failed:\n{out}\n{err}")
        runs.append(result)
    return runs


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.146 / 100)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3,
                    help="cached runs per rank count, interleaved; the median is reported")
    ap.add_argument("--ceiling", action="store_true",
                    help="also time two independent one-rank runs at once (the machine's "
                         "two-core ceiling for the speed-up)")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="config override for the benchmarked run (as in python -m psph)")
    ap.add_argument("--variant", action="append", default=[], metavar="LABEL=KEY=VALUE[,KEY=VALUE]",
                    help="instead of rank counts, compare config variants on one rank (each run "
                         "alone, the variants interleaved), e.g. paei=density.correction=paei")
    ap.add_argument("--json", metavar="FILE", help="with --variant: also write the results here")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    for name, value in (("--repeat", args.repeat), ("--steps", args.steps), *(("--ranks", r) for r in args.ranks)):
        if value < 1:
            ap.error(f"{name} {value}: expected at least 1")
    if not args.dx > 0:
        ap.error(f"--dx {args.dx}: expected a positive spacing")
    if args.worker:
        _worker(args)
        return
    if args.variant:
        variants = dict(_parse_variant(v) for v in args.variant)
        refuse_bad_input(PROG, lambda: [bench_config(args.dx, args.steps, args.set + sets)
                                        for sets in variants.values()])
        _compare_variants(args, variants)
        return
    refuse_bad_input(PROG, lambda: bench_config(args.dx, args.steps, args.set))
    _compare_rank_counts(args)


def _compare_rank_counts(args: argparse.Namespace) -> None:
    """The table over ``--ranks``: each count compiled once (a fresh numba
    cache), then ``--repeat`` interleaved cached runs, the median reported."""
    print(f"dam break, dx = {args.dx:g} m, {args.steps} steps (machine: {os.cpu_count()} cores); "
          f"median of {args.repeat} interleaved cached runs (min in brackets); speed-up against "
          f"{args.ranks[0]} rank(s)")
    print(f"{'ranks':>5} {'particles':>9} {'steps':>5} {'loop s':>14} {'us/p-step':>9} {'core-us':>8} "
          f"{'speed-up':>8} {'eff.':>5} {'comm %':>6} {'MiB/rank':>8} {'B/part':>7} {'compile s':>9} {'cached s':>8}")
    caches = {r: tempfile.mkdtemp(prefix=f"psph-bench-numba-{r}-") for r in args.ranks}
    try:
        cold = {r: _launch(r, args.dx, args.steps, caches[r], args.set) for r in args.ranks}
        warm: dict[int, list[dict]] = {r: [] for r in args.ranks}
        pairs: list[list[dict]] = []
        for _ in range(args.repeat):  # interleaved, so that a slow spell of the VM hits all counts
            for r in args.ranks:
                warm[r].append(_launch(r, args.dx, args.steps, caches[r], args.set))
            if args.ceiling:
                pairs.append(_launch_pair(args.dx, args.steps, caches[args.ranks[0]], args.set))
    finally:
        for c in caches.values():
            shutil.rmtree(c, ignore_errors=True)
    base = None
    for ranks in args.ranks:
        runs = sorted(warm[ranks], key=lambda w: w["loop_s"])
        mid = runs[len(runs) // 2]
        n, steps, loop = mid["n"], mid["steps"], mid["loop_s"]
        us = loop / (n * steps) * 1e6
        base = base or loop
        speed = base / loop
        rss = max(mid["rss_mib"])
        loops = f"{loop:.2f} [{runs[0]['loop_s']:.2f}]"
        print(f"{ranks:5d} {n:9d} {steps:5d} {loops:>14} {us:9.3f} {us * ranks:8.3f} {speed:8.2f} "
              f"{speed / ranks:5.2f} {100 * mid['comm_s'] / loop:6.1f} {rss:8.1f} "
              f"{rss * 2**20 * ranks / n:7.0f} {cold[ranks]['compile_s']:9.2f} {mid['compile_s']:8.2f}")
    if pairs and 1 in warm:
        _print_ceiling(warm[1], pairs, warm.get(2))


def _parse_variant(text: str) -> tuple[str, list[str]]:
    """'label=section.key=value,section.key=value' -> (label, overrides)."""
    label, sep, sets = text.partition("=")
    if not sep or not label or not sets:
        raise SystemExit(f"--variant {text!r}: expected LABEL=SECTION.KEY=VALUE[,SECTION.KEY=VALUE]")
    return label, sets.split(",")


def _compare_variants(args: argparse.Namespace, variants: dict[str, list[str]]) -> None:
    """Cost of config variants on one rank: each variant compiled once, then
    ``--repeat`` rounds of one cached run per variant, one run at a time.
    Reported: the fastest and the median loop time of each, and the ratio
    of its fastest to the first variant's fastest (the VM's noise only ever
    slows a run down, so the fastest run is the least disturbed one)."""
    cache = tempfile.mkdtemp(prefix="psph-bench-numba-variants-")
    times: dict[str, list[dict]] = {label: [] for label in variants}
    try:
        for sets in variants.values():
            _launch(1, args.dx, args.steps, cache, args.set + sets)
        for _ in range(args.repeat):
            for label, sets in variants.items():
                times[label].append(_launch(1, args.dx, args.steps, cache, args.set + sets))
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    results, base = {}, None
    print(f"dam break, dx = {args.dx:g} m, {args.steps} steps, one rank; fastest and median of "
          f"{args.repeat} interleaved runs per variant")
    for label, runs in times.items():
        ordered = sorted(runs, key=lambda w: w["loop_s"])
        fast, mid = ordered[0], ordered[len(ordered) // 2]
        base = base or fast["loop_s"]
        per = 1e6 / (fast["n"] * fast["steps"])
        results[label] = {"overrides": variants[label], "n": fast["n"], "steps": fast["steps"],
                          "us_per_particle_step": fast["loop_s"] * per,
                          "median_us_per_particle_step": mid["loop_s"] * per,
                          "relative": fast["loop_s"] / base, "all_loop_s": [w["loop_s"] for w in runs]}
        print(f"{label:>12} {fast['n']:8d} particles  {fast['loop_s'] * per:7.3f} us/p-step "
              f"(median {mid['loop_s'] * per:.3f})  x{fast['loop_s'] / base:5.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")


def _median_loop(runs: list[dict]) -> float:
    return sorted(w["loop_s"] for w in runs)[len(runs) // 2]


def _print_ceiling(alone: list[dict], pairs: list[list[dict]],
                   two_ranks: list[dict] | None = None) -> None:
    """Two independent runs at once against one alone (medians): a 2-rank run
    cannot beat 2 t_alone / t_pair, whatever its communication."""
    t_alone = _median_loop(alone)
    t_pair = sorted(max(a["loop_s"], b["loop_s"]) for a, b in pairs)[len(pairs) // 2]
    ceiling = 2 * t_alone / t_pair
    print(f"ceiling: two independent 1-rank runs at once take {t_pair:.2f} s (the slower of the two, "
          f"median) against {t_alone:.2f} s alone: at most {ceiling:.2f}x on 2 cores")
    if two_ranks:
        speed_up = t_alone / _median_loop(two_ranks)
        print(f"the 2-rank speed-up {speed_up:.2f}x is {speed_up / ceiling:.0%} of that ceiling")


if __name__ == "__main__":
    set_mpi_io_defaults()  # before mpi4py's import (MPI_Init)
    main()
