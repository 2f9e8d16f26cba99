"""The output folder: making it ready, and the checks that keep a run
from destroying output (another run's checkpoints, a restart that would
cut back output that later checkpoints continue).  Each function runs on
one rank (the file system is shared); the caller wraps it in
``Comm.agree`` so that a refusal is raised on every rank.
"""
from __future__ import annotations

import fcntl
import os
import re
import shutil
import socket
import sys
import time
from pathlib import Path
from typing import IO

from psph.config import Config
from psph.errors import ConfigError, OutputError
from psph.io.checkpoint import checkpoint_step, list_checkpoints, read_checkpoint_attrs
from psph.io.hdf5 import read_attrs, write_refusal


def refuse_earlier_checkpoints(out_dir: Path) -> None:
    """A fresh run into a folder that holds another run's checkpoints would
    replace the result file they continue, and its own checkpoints would be
    pruned as older than those (output.checkpoint_keep): ConfigError, with
    the ways out.  (Call on one rank; the file system is shared.)"""
    folder = out_dir / "checkpoints"
    found = list_checkpoints(folder)
    if found:
        raise ConfigError(f"{out_dir} holds {len(found)} checkpoint(s) of an earlier run in "
                          f"{folder}: continue that run with --restart {found[-1]}, or remove "
                          f"{folder}, or choose another --out")


def remove_earlier_blowup_dump(out_dir: Path) -> None:
    """The blow-up dump of an earlier run in this folder describes a result
    file that a fresh run replaces; left there, it would pass for this run's
    (postproc/compare_density takes it as the sign of a blow-up).  Removed,
    with a warning.  (Call on one rank.)"""
    dump = out_dir / "blowup.h5"
    if dump.exists():
        dump.unlink()
        sys.stderr.write(f"psph: warning: removed {dump}, the blow-up dump of an earlier run\n")


# Open MPI's OMPIO takes a lock file NAME-<jobid>-<pid>.lock beside every
# file it opens (its "lockedfile" shared-file-pointer component; see
# psph.parallel.environment) and removes it on close: a killed or aborted
# run leaves it behind.  Checkpoints and the blow-up dump are written as
# NAME.h5.tmp and renamed (psph.io.checkpoint), so theirs are NAME.h5.tmp-...
MPI_IO_LOCK = re.compile(r".+\.h5(\.tmp)?-\d+-\d+\.lock")


def remove_stale_mpi_io_locks(out_dir: Path) -> int:
    """Remove the MPI-IO lock files that a killed or aborted run left beside
    its HDF5 files in ``out_dir`` and ``out_dir/checkpoints``; returns how
    many.  Only while this run holds the folder's lock
    (:func:`lock_output_folder`), so no other job's are open.  (Call on one rank.)"""
    removed = 0
    for folder in (out_dir, out_dir / "checkpoints"):
        if not folder.is_dir():
            continue
        for path in folder.iterdir():
            if MPI_IO_LOCK.fullmatch(path.name) and path.is_file():
                path.unlink(missing_ok=True)
                removed += 1
    return removed


def make_output_folder(out_dir: Path) -> None:
    """Create the output folder (and its parents), or ConfigError naming why
    not: checked before the set-up, so a bad --out costs no compile time.
    (Call on one rank.)"""
    try:
        if out_dir.exists() and not out_dir.is_dir():
            raise ConfigError(f"output folder {out_dir} (--out): exists and is not a folder")
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # e.g. a parent folder that may not be searched
        raise ConfigError(f"output folder {out_dir} (--out): cannot create it "
                          f"({exc.strerror or exc})") from None
    refusal = write_refusal(out_dir)
    if refusal:
        raise ConfigError(f"output folder {out_dir} (--out): cannot write in it ({refusal})")
    for name in ("result.h5", "result.xmf"):  # the XDMF index is written at the end of the run
        if (out_dir / name).is_dir():
            raise ConfigError(f"output folder {out_dir} (--out): {out_dir / name} is a folder")
    if (out_dir / "checkpoints").exists() and not (out_dir / "checkpoints").is_dir():
        raise ConfigError(f"output folder {out_dir} (--out): {out_dir / 'checkpoints'} is not a folder")


LOCK_NAME = ".psph.lock"


def lock_output_folder(out_dir: Path) -> IO[str] | None:
    """An exclusive lock on ``out_dir/.psph.lock``, held while the returned
    file stays open: a second psph run into the same folder at the same time
    is a ConfigError naming the first, instead of two jobs writing one
    result file (the later one truncating the earlier one's output, both
    ending with exit 0).  flock(2) locks go with the process, also on
    SIGKILL, so a crashed run leaves no stale lock; the file itself stays.
    None, with a warning, on a file system without locks.  (Call on one rank.)"""
    path = out_dir / LOCK_NAME
    try:
        fh = open(path, "a+")
    except OSError as exc:
        raise ConfigError(f"output folder {out_dir} (--out): cannot open {path} ({exc.strerror or exc})") from None
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.seek(0)
        holder = fh.read().strip() or "holder unknown"
        fh.close()
        raise ConfigError(f"output folder {out_dir} (--out) is in use by another psph run ({holder}); "
                          f"wait for it to end, or choose another --out") from None
    except OSError as exc:  # e.g. ENOLCK
        fh.close()
        sys.stderr.write(f"psph: warning: cannot lock {path} ({exc.strerror or exc}): another run "
                         f"into {out_dir} at the same time would go unnoticed\n")
        return None
    fh.seek(0)
    fh.truncate()
    fh.write(f"pid {os.getpid()} on {socket.gethostname()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
    fh.flush()
    return fh


def prepare_output(out_dir: Path, fresh: bool) -> IO[str] | None:
    """The output folder made ready: created and writable, locked for this
    run (:func:`lock_output_folder`; the caller closes the returned file at
    the end), free of MPI-IO lock files a killed run left, and for a fresh
    run free of an earlier run's checkpoints and blow-up dump."""
    make_output_folder(out_dir)
    lock = lock_output_folder(out_dir)
    try:
        if lock is not None:  # without the folder lock another job's may be live
            remove_stale_mpi_io_locks(out_dir)
        if fresh:
            refuse_earlier_checkpoints(out_dir)
            remove_earlier_blowup_dump(out_dir)
    except BaseException:
        if lock is not None:
            lock.close()
        raise
    return lock


def check_restart(cfg: Config, checkpoint: Path, out_dir: Path, step: int, t: float,
                  run_id: str) -> None:
    """ConfigError for a restart that would run nothing, that would cut back
    a result file whose later output has later checkpoints in the same
    folder (the cut would lose that output for good, and pruning would take
    the stale checkpoints for the newest), or whose folder holds another
    run's checkpoints (pruning would delete them).  (Call on one rank.)"""
    run = cfg.run
    if run.max_steps and run.max_steps <= step:
        raise ConfigError(f"--restart {checkpoint}: run.max_steps = {run.max_steps} is not beyond "
                          f"the checkpoint's step {step} (steps count from the run's start; "
                          f"give a larger --max-steps, or 0 for no limit)")
    if t >= run.end_time - run.time_tolerance:
        raise ConfigError(f"--restart {checkpoint}: run.end_time = {run.end_time:g} s is not beyond "
                          f"the checkpoint's time {t:.6g} s (give a later --end-time)")
    present = list_checkpoints(out_dir / "checkpoints")
    later = [c for c in present if checkpoint_step(c) > step]
    if later:
        raise ConfigError(f"--restart {checkpoint}: {out_dir} holds later checkpoints (up to "
                          f"{later[-1].name}); continuing here from step {step} would discard "
                          f"their output.  Restart from {later[-1]}, or continue from this one "
                          f"into another folder (--out), or remove the later checkpoints")
    for c in present:
        if c.resolve() != checkpoint.resolve() and _run_id_of(c) != run_id:
            raise ConfigError(f"--restart {checkpoint}: {out_dir / 'checkpoints'} holds checkpoints "
                              f"of another run ({c.name}), which this run's pruning would delete; "
                              f"choose an empty --out folder")


def _run_id_of(checkpoint: Path) -> str | None:
    try:
        return str(read_checkpoint_attrs(checkpoint).get("run_id"))
    except OutputError:
        return None  # unreadable: not this run's either


def copy_result(original: Path, result: Path, run_id: str) -> bool:
    """A restart into another folder starts from a copy of the result file;
    True when this call made the copy.  A result file already in that
    folder is refused, not reused: it holds other output (another run, or
    a branch of this one continued from another checkpoint), and cutting it
    back to this checkpoint's frame and record counts would mix the two.
    (Call on one rank.)"""
    in_place = result.resolve() == original.resolve()
    if in_place and result.exists():
        return False
    if result.exists():
        _refuse_existing_result(result, run_id)
    if not original.exists():
        into = "" if in_place else f" into {result.parent}"
        raise ConfigError(f"cannot continue the run{into}: its result file {original} (beside "
                          f"the checkpoints/ folder) does not exist")
    try:
        shutil.copyfile(original, result)
    except OSError as exc:
        raise ConfigError(f"cannot copy {original} to {result} (--out): "
                          f"{exc.strerror or exc}") from None
    return True


def _refuse_existing_result(result: Path, run_id: str) -> None:
    try:
        found = str(read_attrs(result).get("run_id", ""))
    except (OSError, UnicodeDecodeError):  # not readable: not this run's output either
        found = ""
    whose = ("output of this run continued from another checkpoint" if found == run_id else
             f"another run (run_id {found or 'none'}, the checkpoint's is {run_id})")
    # continuing in place is advice only for this run's own output with its
    # checkpoints beside it (a branch continued into --out has them only if it
    # checkpointed; beside another run's result file they continue no output)
    checkpoints = result.parent / "checkpoints"
    own = found == run_id and bool(list_checkpoints(checkpoints))
    also = f", or continue from {checkpoints} in place" if own else ""
    raise ConfigError(f"cannot continue the run into {result.parent} (--out): its result file holds "
                      f"{whose}; choose an empty --out folder{also}")
