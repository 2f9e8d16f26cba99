"""Checkpoint files: everything that affects the future of a run.

Layout of DIR/checkpoints/step_NNNNNNNN.h5 (one file per checkpoint):

    /             attrs: format, format_version, psph_version, case, config
                  (TOML text), run_id (the result file's), step, time, dt,
                  n_total, n_ranks, frame, last_frame_step, wall_seconds,
                  and the result file's series lengths as series:<group>/<name>
    /particles/   one dataset per particle field (psph.particles.ALL_FIELDS:
                  x, y, vx, vy, rho, p, m, ax, ay, drho, bx, by, kind, gid,
                  body), N rows in ascending gid order
    /bodies       (n_bodies, 9): x, y, theta, vx, vy, omega, fx, fy, torque

Rows are in gid order, so a checkpoint does not depend on the rank count
that wrote it and can be read back on any other.  Writing is collective
(mpio driver) and atomic: the file is written under a temporary name and
renamed by rank 0 only once every rank has closed it, so a kill at any
moment leaves the previous checkpoints intact.
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any, Mapping

import h5py
import numpy as np

from psph.errors import OutputError
from psph.io.hdf5 import decoded_attrs, open_parallel, write_rows_collective

FORMAT = "psph-checkpoint"
FORMAT_VERSION = 1
_NAME = re.compile(r"^step_(\d{8,})\.h5$")


def checkpoint_name(step: int) -> str:
    return f"step_{step:08d}.h5"


def checkpoint_step(path: str | Path) -> int:
    """The step in a checkpoint's file name (-1 for another name)."""
    m = _NAME.match(Path(path).name)
    return int(m.group(1)) if m else -1


def list_checkpoints(directory: str | Path) -> list[Path]:
    """The complete checkpoints in ``directory``, oldest first."""
    d = Path(directory)
    if not d.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in d.iterdir() if (m := _NAME.match(p.name))]
    return [p for _, p in sorted(found)]


def write_checkpoint(path: str | Path, mpi_comm: Any, attrs: Mapping[str, Any], n_total: int,
                     lo: int, columns: Mapping[str, np.ndarray], bodies: np.ndarray) -> Path:
    """Collectively write this rank's rows [lo, lo + len) of every column to
    ``path``, atomically: under a temporary name, renamed (by rank 0) once
    every rank has closed the file."""
    final = Path(path)
    rank = mpi_comm.Get_rank()
    if rank == 0:
        final.parent.mkdir(parents=True, exist_ok=True)
    mpi_comm.Barrier()
    tmp = final.with_name(final.name + ".tmp")
    f = open_parallel(tmp, "w", mpi_comm)
    try:
        f.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, **attrs})
        group = f.create_group("particles")
        for name, values in columns.items():
            dset = group.create_dataset(name, shape=(n_total,), dtype=values.dtype)
            write_rows_collective(dset, lo, np.ascontiguousarray(values))
        f.create_dataset("bodies", data=np.asarray(bodies, dtype=np.float64).reshape(-1, 9))
    finally:
        f.close()
    mpi_comm.Barrier()  # every rank's data is in the file before it gets its name
    if rank == 0:
        os.replace(tmp, final)
        _fsync_directory(final.parent)
    mpi_comm.Barrier()
    return final


def prune_checkpoints(directory: str | Path, keep: int) -> None:
    """Delete all but the newest ``keep`` checkpoints, and the temporary files
    of writes that were killed (call on one rank only)."""
    d = Path(directory)
    for old in list_checkpoints(d)[:-keep]:
        old.unlink()
    for stale in d.glob("step_*.h5.tmp"):
        stale.unlink()


def _fsync_directory(d: Path) -> None:
    fd = os.open(d, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def read_checkpoint(path: str | Path, mpi_comm: Any, lo: int, hi: int
                    ) -> tuple[dict[str, Any], dict[str, np.ndarray], np.ndarray]:
    """(attrs, this rank's rows [lo, hi) of every particle field, bodies).
    Collective: every rank opens the file, each reads its own slab."""
    p = Path(path)
    if not p.is_file():
        raise OutputError(f"checkpoint {p} does not exist")
    f = open_parallel(p, "r", mpi_comm)
    try:
        attrs = decoded_attrs(f)
        if attrs.get("format") != FORMAT or attrs.get("format_version") != FORMAT_VERSION:
            raise OutputError(f"{p} is not a psph checkpoint (format {FORMAT} version {FORMAT_VERSION})")
        if "particles" not in f or "bodies" not in f:
            raise OutputError(f"checkpoint {p} is incomplete (no /particles or /bodies)")
        _check_shapes(p, f, attrs)
        columns = {name: f["particles"][name][lo:hi] for name in f["particles"]}
        bodies = f["bodies"][()]
    except (KeyError, OSError, UnicodeDecodeError) as exc:
        raise OutputError(f"cannot read checkpoint {p}: {exc}") from None
    finally:
        f.close()
    return attrs, columns, bodies


def _check_shapes(p: Path, f: Any, attrs: dict[str, Any]) -> None:
    """Every particle field holds n_total rows and /bodies 9 columns: a
    damaged file must not reach the kernels (they do not bound-check)."""
    try:
        n_total = int(attrs.get("n_total", -1))
    except (TypeError, ValueError):
        raise OutputError(f"checkpoint {p}: attribute n_total = {attrs['n_total']!r} is not an integer") from None
    if not isinstance(f["particles"], h5py.Group) or not isinstance(f["bodies"], h5py.Dataset):
        raise OutputError(f"checkpoint {p} is damaged: /particles must be a group and /bodies a dataset")
    for name, dset in f["particles"].items():
        if not isinstance(dset, h5py.Dataset) or dset.shape != (n_total,):
            raise OutputError(f"checkpoint {p} is damaged: /particles/{name} has shape "
                              f"{getattr(dset, 'shape', None)}, expected ({n_total},)")
    if len(f["bodies"].shape) != 2 or f["bodies"].shape[1] != 9:
        raise OutputError(f"checkpoint {p} is damaged: /bodies has shape {f['bodies'].shape}, "
                          f"expected (n_bodies, 9)")


def read_checkpoint_attrs(path: str | Path) -> dict[str, Any]:
    """The root attributes of a checkpoint (serial read, e.g. for the CLI)."""
    p = Path(path)
    try:
        with h5py.File(str(p), "r") as f:
            attrs = decoded_attrs(f)
    except (OSError, UnicodeDecodeError) as exc:
        raise OutputError(f"cannot read checkpoint {p}: {exc}") from None
    if attrs.get("format") != FORMAT:
        raise OutputError(f"{p} is not a psph checkpoint")
    return attrs
