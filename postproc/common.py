"""Reading psph result files (h5py + numpy only; no psph import), so these
scripts work on any result file without the solver installed."""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Iterator

import h5py
import numpy as np

HERE = Path(__file__).resolve().parent
REFERENCE_DAM_BREAK = HERE / "data" / "koshizuka_oka_1996_surge_front.csv"


def study_arguments(description: str, doc_name: str) -> tuple[Path, Path]:
    """(STUDY_DIR, --doc path) of a study script; the document defaults to
    docs/<doc_name> of this checkout."""
    import argparse

    ap = argparse.ArgumentParser(description=description,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study")
    ap.add_argument("--doc", default=str(HERE.parent / "docs" / doc_name))
    args = ap.parse_args()
    return Path(args.study), Path(args.doc)


def read_config(path: str | Path) -> dict:
    """The effective configuration stored in the result file's root attrs."""
    with h5py.File(str(path), "r") as f:
        text = f.attrs["config"]
    return tomllib.loads(text.decode() if isinstance(text, bytes) else text)


def frames(path: str | Path, fields: tuple[str, ...] = ("kind", "x", "p")) -> Iterator[dict]:
    """Yield the frames in order: dict with time, step and the named fields."""
    with h5py.File(str(path), "r") as f:
        for name in sorted(f["frames"]):
            g = f["frames"][name]
            d = {k: g[k][()] for k in fields}
            d["time"] = float(g.attrs["time"])
            d["step"] = int(g.attrs["step"])
            yield d


def series(path: str | Path, group: str) -> dict[str, np.ndarray]:
    with h5py.File(str(path), "r") as f:
        return {k: f[group][k][()] for k in f[group]}


def frame_at(path: str | Path, time: float, fields: tuple[str, ...] = ("kind", "x", "p", "v", "rho")) -> dict:
    """The frame whose time is nearest ``time``."""
    best = None
    for fr in frames(path, ("kind",)):
        if best is None or abs(fr["time"] - time) < abs(best["time"] - time):
            best = fr
    if best is None:
        raise SystemExit(f"{path} has no frames")
    for fr in frames(path, fields):
        if fr["step"] == best["step"] and fr["time"] == best["time"]:
            return fr
    raise SystemExit("frame vanished while reading")


def savefig(fig, path: str | Path) -> None:
    fig.savefig(str(path), dpi=120, bbox_inches="tight")
    print(f"wrote {path}")
