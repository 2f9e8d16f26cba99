"""Saving and restoring a run's state (checkpoints, the blow-up dump).

A :class:`Snapshot` is everything that affects the future of a run: the
particles (every field, including the rates of the last force evaluation
that the next kick uses), the bodies' state with their last loads, time,
step and the next dt; :class:`Schedule` is where the output stands.  The
physics does not depend on how the particles are split over ranks (the
rank-count independence of DESIGN section 6), so a checkpoint stores them
in gid order and any rank count can continue from it.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import psph
from psph.config import Config
from psph.config_text import to_toml
from psph.errors import OutputError
from psph.io.checkpoint import checkpoint_name, prune_checkpoints, read_checkpoint, write_checkpoint
from psph.parallel.comm import Comm
from psph.parallel.halo import gid_bounds, redistribute_by_gid
from psph.particles import ALL_FIELDS, Particles
from psph.physics.body import BodyState
from psph.physics.fluid import eos_pressure

BODY_FIELDS = tuple(f.name for f in dataclasses.fields(BodyState))
REQUIRED_ATTRS = ("run_id", "step", "time", "dt", "n_total", "frame", "last_frame_step",
                  "wall_seconds")


@dataclass
class Schedule:
    """Where the output stands: the index and step of the last frame written,
    the result file's series lengths at the last flush, the wall time before
    this process started (restarts), and when the last checkpoint was written."""

    run_id: str = ""  # shared by the result file and its checkpoints
    frame: int = 0
    last_frame_step: int = 0
    wall_offset: float = 0.0
    last_checkpoint_wall: float = 0.0
    series_lengths: dict[str, int] = field(default_factory=dict)


@dataclass
class Snapshot:
    """A run's state at the end of a step."""

    owned: Particles
    t: float
    step: int
    dt: float
    bodies: list[BodyState]


def with_current_pressure(snap: Snapshot, cfg: Config) -> Snapshot:
    """``snap`` with its fluid particles' p set to the EOS pressure of their
    rho (the solver computes the fluid's p only where it uses it, in the
    force evaluation's view and for frames, so ``owned.p`` of fluid
    particles is otherwise that of the last frame); other fields shared."""
    o = snap.owned
    p = o.p.copy()
    eos_pressure(o.rho, o.kind, cfg.fluid.rho0, cfg.tait_b, cfg.fluid.gamma, p)
    return dataclasses.replace(snap, owned=dataclasses.replace(o, p=p))


def save(path: Path, comm: Comm, snap: Snapshot, schedule: Schedule, cfg: Config,
         n_total: int, extra: dict | None = None) -> Path:
    """Write ``snap`` as a checkpoint file at ``path`` (collective, atomic)."""
    o = snap.owned
    rows = np.stack([getattr(o, f).astype(np.float64) for f in ALL_FIELDS], axis=1)
    lo, block = redistribute_by_gid(comm, o.gid, rows, n_total)
    dtypes = {f: getattr(o, f).dtype for f in ALL_FIELDS}
    columns = {f: block[:, c].astype(dtypes[f]) for c, f in enumerate(ALL_FIELDS)}
    attrs = {"psph_version": psph.__version__, "case": cfg.case, "config": to_toml(cfg),
             "step": snap.step, "time": snap.t, "dt": snap.dt, "n_total": n_total,
             "n_ranks": comm.size, "run_id": schedule.run_id, "frame": schedule.frame,
             "last_frame_step": schedule.last_frame_step, "wall_seconds": schedule.wall_offset,
             **{f"series:{k}": v for k, v in schedule.series_lengths.items()}, **(extra or {})}
    bodies = np.array([[getattr(b, f) for f in BODY_FIELDS] for b in snap.bodies]).reshape(-1, 9)
    return write_checkpoint(path, comm.mpi, attrs, n_total, lo, columns, bodies)


def save_checkpoint(out_dir: Path, comm: Comm, snap: Snapshot, schedule: Schedule,
                    cfg: Config, n_total: int) -> Path:
    """A numbered checkpoint in out_dir/checkpoints, keeping the newest
    ``output.checkpoint_keep``."""
    directory = out_dir / "checkpoints"
    path = save(directory / checkpoint_name(snap.step), comm, snap, schedule, cfg, n_total)
    if comm.rank == 0:
        prune_checkpoints(directory, cfg.output.checkpoint_keep)
    comm.barrier()
    return path


def load(path: Path, comm: Comm, n_total: int) -> tuple[Snapshot, Schedule, dict]:
    """Read a checkpoint on any rank count.  Each rank gets a slab of the
    particles in gid order; the domain then hands them to their owners."""
    bounds = gid_bounds(n_total, comm.size)
    lo, hi = int(bounds[comm.rank]), int(bounds[comm.rank + 1])
    attrs, columns, bodies = read_checkpoint(path, comm.mpi, lo, hi)
    missing = [k for k in REQUIRED_ATTRS if k not in attrs]
    if missing:
        raise OutputError(f"checkpoint {path} lacks {', '.join(missing)} (written by another psph version?)")
    if int(attrs["n_total"]) != n_total or set(columns) != set(ALL_FIELDS):
        raise OutputError(f"checkpoint {path} holds {attrs['n_total']} particles with fields "
                          f"{sorted(columns)}; this case has {n_total} with {sorted(ALL_FIELDS)}")
    owned = Particles.from_arrays(**columns)
    states = [BodyState(**dict(zip(BODY_FIELDS, map(float, row)))) for row in bodies]
    try:
        snap = Snapshot(owned, float(attrs["time"]), int(attrs["step"]), float(attrs["dt"]), states)
        series = {k[len("series:"):]: int(v) for k, v in attrs.items() if k.startswith("series:")}
        schedule = Schedule(run_id=str(attrs["run_id"]), frame=int(attrs["frame"]),
                            last_frame_step=int(attrs["last_frame_step"]),
                            wall_offset=float(attrs["wall_seconds"]),
                            last_checkpoint_wall=float(attrs["wall_seconds"]), series_lengths=series)
    except (TypeError, ValueError) as exc:
        raise OutputError(f"checkpoint {path} is damaged: an attribute has the wrong type ({exc})") from None
    return snap, schedule, attrs


class LastGood:
    """The owned particles (and the rest of the state) at the end of the
    previous step, written out when the next step blows up.  Kept by
    reference, without a copy: a step writes new arrays and never the ones
    it starts from (solver.advance; tests/test_blowup.py checks the dump
    against the uninterrupted run).  Copying the five fields the step once
    wrote in place cost 0.8 ms a step at 92k particles (2%)."""

    def __init__(self) -> None:
        self.snapshot: Snapshot | None = None

    def keep(self, owned: Particles, t: float, step: int, dt: float,
             bodies: list[BodyState]) -> None:
        self.snapshot = Snapshot(owned, t, step, dt,
                                 [dataclasses.replace(b) for b in bodies])
