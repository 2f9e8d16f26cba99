#!/usr/bin/env python3
"""Particles of one frame coloured by pressure.

    python postproc/snapshot.py RESULT.h5 --time T [--png F]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import checked_result, checked_time, frame_at, read_config, run_script, savefig  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("result")
    ap.add_argument("--time", type=float, required=True)
    ap.add_argument("--png", default=None)
    args = ap.parse_args()
    checked_time("--time", args.time)
    args.result = checked_result(args.result)
    fr = frame_at(args.result, args.time, ("kind", "x", "p"))
    cfg = read_config(args.result)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    fl = fr["kind"] == 0
    s = max(0.5, 4000.0 / max(1, fl.sum()))
    ax.scatter(fr["x"][~fl, 0], fr["x"][~fl, 1], s=s, c="0.6", marker="s", lw=0)
    sc = ax.scatter(fr["x"][fl, 0], fr["x"][fl, 1], s=s, c=fr["p"][fl], cmap="viridis", lw=0)
    fig.colorbar(sc, ax=ax, label="p [Pa]")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{cfg['case']}, t = {fr['time']:.4f} s (step {fr['step']})")
    out = args.png or Path(args.result).with_name(f"snapshot_t{fr['time']:.4f}.png")
    savefig(fig, out)


if __name__ == "__main__":
    run_script(main)
