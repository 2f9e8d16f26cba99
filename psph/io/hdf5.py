"""The result file: one HDF5 file per run, written collectively with h5py's
``mpio`` driver (a one-rank run takes the same path).

Layout (DESIGN section 7):

    /                 attrs: psph_version, source_revision, software, case,
                      config (TOML text), n_ranks, run_id, segments (K, 2):
                      [first step, n_ranks] of each segment of the run (a
                      fresh start, then each restart); source_revision,
                      software, config and n_ranks are the latest segment's
    /frames/NNNNNN/   attrs: time, step; datasets gid, kind, x (N,2), v (N,2),
                      rho, p, m, rows in ascending gid order
    /diagnostics/     time series (one dataset per quantity)
    /body/            time series of the bodies (floating_body, the gate)

Frame rows arrive already split by gid block (rank r holds the rows
[lo_r, hi_r)); each rank writes its slab in one collective call, so the file
does not depend on the rank count.  Time series hold values that are
identical on every rank: rank 0 writes them, all ranks take part in the
(collective) creation and resizing.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import h5py
import numpy as np

from psph.errors import OutputError

FRAME_FIELDS = {"gid": ((), np.int64), "kind": ((), np.int8), "x": ((2,), np.float64),
                "v": ((2,), np.float64), "rho": ((), np.float64), "p": ((), np.float64),
                "m": ((), np.float64)}


def open_parallel(path: str | Path, mode: str, mpi_comm: Any) -> h5py.File:
    """Open an HDF5 file with the mpio driver on ``mpi_comm``."""
    os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")
    paths = mpi_comm.allgather(str(Path(path).resolve()))
    if len(set(paths)) != 1:  # a collective open of different files would hang
        raise OutputError(f"ranks disagree on the result file: {sorted(set(paths))}")
    try:
        return h5py.File(str(path), mode, driver="mpio", comm=mpi_comm)
    except (OSError, BlockingIOError) as exc:
        raise OutputError(f"cannot open {path} ({mode}): {exc}{_os_reason(Path(path), mode)}") from None


def _os_reason(path: Path, mode: str) -> str:
    """What the operating system says about writing ``path``: MPI-IO's
    errors (e.g. MPI_ERR_OTHER) do not name the cause."""
    if mode == "r":
        return "" if path.is_file() else "; no such file"
    refusal = write_refusal(path.parent)
    return f"; the folder says: {refusal}" if refusal else ""


def write_refusal(folder: Path) -> str | None:
    """Why a file cannot be created in ``folder`` (None if it can): a probe
    file is written and removed, as os.access says yes to root even where
    the file system says no.  The probe is named per process (ranks race)."""
    probe = folder / f".psph_write_test_{os.getpid()}"
    try:
        with open(probe, "a"):
            pass
        probe.unlink()
    except OSError as exc:
        return str(exc.strerror or exc)
    return None


class ResultWriter:
    """Collective writer of one result file."""

    def __init__(self, path: str | Path, mpi_comm: Any, attrs: Mapping[str, Any] | None = None,
                 mode: str = "w") -> None:
        """A new result file (mode "w", with the root ``attrs``), or an
        existing one reopened (mode "r+", see :meth:`resume`)."""
        self.path = Path(path)
        self.rank = mpi_comm.Get_rank()
        self.file = open_parallel(self.path, mode, mpi_comm)
        if mode == "w":
            self.file.attrs.update(attrs or {})
            self.file.create_group("frames")
        self._series: dict[str, dict[str, list]] = {}

    @classmethod
    def resume(cls, path: str | Path, mpi_comm: Any, n_frames: int,
               series_lengths: Mapping[str, int], run_id: str, step: int,
               attrs: Mapping[str, Any]) -> "ResultWriter":
        """Reopen a result file to continue a run from a checkpoint: keep the
        first ``n_frames`` frames and the first ``series_lengths["group/name"]``
        records of each time series (what the file held when the checkpoint
        was written), drop whatever came later.  The file must carry the
        checkpoint's ``run_id``: a result file of another run is never touched.
        The root attributes are updated with ``attrs`` (the new segment's
        config and n_ranks), and ``segments`` gets the row [step, n_ranks],
        replacing the segments that started after ``step`` (dropped with
        their output)."""
        if not Path(path).is_file():
            raise OutputError(f"cannot restart: the result file {path} does not exist")
        self = cls(path, mpi_comm, mode="r+")
        try:
            found = str(decoded_attrs(self.file).get("run_id", ""))
            if found != run_id:
                raise OutputError(f"cannot restart into {self.path}: it holds another run "
                                  f"(run_id {found or 'none'}, the checkpoint's is {run_id}); "
                                  f"choose an empty --out folder")
            _truncate(self.file, n_frames, series_lengths)
            _start_segment(self.file, step, attrs)
        except OutputError:
            self.file.close()
            raise
        self.file.flush()
        return self

    def series_lengths(self) -> dict[str, int]:
        """Records in the file per time series dataset ("group/name"), call
        after :meth:`flush`.  Every group but /frames is a time series,
        including those a resumed run has not yet recorded into: a
        checkpoint written before a restarted run's first record must still
        keep the records of the earlier segments."""
        return {key: int(self.file[key].shape[0]) for key in series_datasets(self.file)}

    # ---------------------------------------------------------- frames
    def write_frame(self, index: int, time: float, step: int, n_total: int,
                    lo: int, block: Mapping[str, np.ndarray]) -> None:
        """Write frame ``index``: this rank's rows [lo, lo + len) of every field."""
        group = self.file["frames"].create_group(f"{index:06d}")
        group.attrs["time"] = float(time)
        group.attrs["step"] = int(step)
        for name, (shape, dtype) in FRAME_FIELDS.items():
            dset = group.create_dataset(name, shape=(n_total, *shape), dtype=dtype)
            data = np.ascontiguousarray(block[name], dtype=dtype)
            write_rows_collective(dset, lo, data)

    # ----------------------------------------------------- time series
    def record(self, series: str, values: Mapping[str, Any]) -> None:
        """Buffer one record of a time series (flushed by :meth:`flush`)."""
        buf = self._series.setdefault(series, {})
        for k, v in values.items():
            buf.setdefault(k, []).append(v)

    def flush(self) -> None:
        """Append the buffered records to the file (collective)."""
        for series, columns in self._series.items():
            group = self.file.require_group(series)
            for name, values in columns.items():
                if not values:
                    continue
                arr = np.asarray(values)
                if name not in group:
                    group.create_dataset(name, shape=(0, *arr.shape[1:]), dtype=arr.dtype,
                                         maxshape=(None, *arr.shape[1:]),
                                         chunks=(1024, *arr.shape[1:]))
                dset = group[name]
                start = dset.shape[0]
                dset.resize(start + arr.shape[0], axis=0)
                if self.rank == 0:
                    dset[start:] = arr
                values.clear()
        self.file.flush()

    def close(self) -> None:
        if self.file.id.valid:
            self.flush()
            self.file.close()


def series_datasets(f: h5py.File) -> list[str]:
    """The time series datasets of a result file, as "group/name": every
    dataset of every group but /frames."""
    return [f"{g}/{n}" for g in f if g != "frames" for n in f[g]]


def _truncate(f: h5py.File, n_frames: int, series_lengths: Mapping[str, int]) -> None:
    """Drop frames from index n_frames on and shorten the series to
    ``series_lengths`` (collective).  Everything is checked before anything
    changes, so a refused restart leaves the file as it was."""
    names = sorted(f["frames"]) if "frames" in f else []
    if len(names) < n_frames or names[:n_frames] != [f"{i:06d}" for i in range(n_frames)]:
        raise OutputError(f"cannot restart: {f.filename} holds {len(names)} frames, "
                          f"the checkpoint expects frames 0..{n_frames - 1}")
    in_file = set(series_datasets(f))
    unlisted = sorted(in_file - set(series_lengths))
    if unlisted:  # every series starts at step 0: the checkpoint must know each one's length
        raise OutputError(f"cannot restart: the checkpoint does not give the length of /{unlisted[0]} "
                          f"(a damaged checkpoint, or one that psph before 2026-12-18 wrote early "
                          f"in a restarted run); restart from an earlier checkpoint")
    for key, length in series_lengths.items():
        if key not in in_file or f[key].shape[0] < length:
            raise OutputError(f"cannot restart: {f.filename} has fewer than {length} /{key} records")
    for name in names[n_frames:]:
        del f["frames"][name]
    for key, length in series_lengths.items():
        f[key].resize(length, axis=0)


def write_rows_collective(dset: h5py.Dataset, lo: int, data: np.ndarray) -> None:
    """Collective write of rows [lo, lo + n); a rank with no rows takes part
    with an empty selection."""
    n = data.shape[0]
    fspace = dset.id.get_space()
    if n == 0:
        fspace.select_none()
        mspace = h5py.h5s.create_simple((1, *data.shape[1:]))
        mspace.select_none()
        data = np.zeros((1, *data.shape[1:]), dtype=data.dtype)
    else:
        start = (lo,) + (0,) * (data.ndim - 1)
        fspace.select_hyperslab(start, data.shape)
        mspace = h5py.h5s.create_simple(data.shape)
    dxpl = h5py.h5p.create(h5py.h5p.DATASET_XFER)
    dxpl.set_dxpl_mpio(h5py.h5fd.MPIO_COLLECTIVE)
    dset.id.write(mspace, fspace, data, dxpl=dxpl)


def read_frames(path: str | Path) -> list[dict[str, Any]]:
    """All frames of a result file (serial read), as dicts of arrays plus time/step."""
    frames = []
    with h5py.File(str(path), "r") as f:
        for name in sorted(f["frames"]):
            g = f["frames"][name]
            d = {k: g[k][()] for k in g}
            d["time"] = float(g.attrs["time"])
            d["step"] = int(g.attrs["step"])
            frames.append(d)
    return frames


def read_series(path: str | Path, series: str) -> dict[str, np.ndarray]:
    with h5py.File(str(path), "r") as f:
        if series not in f:
            raise OutputError(f"{path} has no /{series} group")
        return {k: f[series][k][()] for k in f[series]}


def read_attrs(path: str | Path) -> dict[str, Any]:
    with h5py.File(str(path), "r") as f:
        return decoded_attrs(f)


def first_segment(n_ranks: int) -> np.ndarray:
    """The ``segments`` attribute of a fresh run: [[0, n_ranks]]."""
    return np.array([[0, n_ranks]], dtype=np.int64)


def _start_segment(f: h5py.File, step: int, attrs: Mapping[str, Any]) -> None:
    """Record a restart at ``step`` in the root attributes (collective)."""
    try:  # a file written before segments were recorded started on its n_ranks
        old = np.asarray(f.attrs.get("segments", first_segment(int(f.attrs.get("n_ranks", 0)))),
                         dtype=np.int64).reshape(-1, 2)
    except (TypeError, ValueError) as exc:
        raise OutputError(f"{f.filename}: damaged root attribute segments ({exc})") from None
    kept = old[old[:, 0] < step]
    f.attrs.update(attrs)
    f.attrs["segments"] = np.vstack([kept, [[step, int(attrs["n_ranks"])]]]).astype(np.int64)


def decoded_attrs(obj: h5py.File | h5py.Group) -> dict[str, Any]:
    """The attributes of a file or group, byte strings decoded."""
    return {k: (v.decode() if isinstance(v, bytes) else v) for k, v in obj.attrs.items()}
