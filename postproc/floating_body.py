#!/usr/bin/env python3
"""Floating body: CG height and heel angle against time, with the exact
hydrostatic equilibrium (psph.exact) as lines (the seed paper's Fig. 3).

    python postproc/floating_body.py RESULT.h5 [--png F]

Prints the final errors (last record, and the mean over the last second)
of the heel angle [deg] and the CG height [in units of L = 1 m].
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import checked_result, fail, frames, read_config, run_script, savefig, series  # noqa: E402


def settled_waterline(cfg: dict, n_fluid: int) -> float:
    """The still-water level once the body floats, for a result file's
    config and its number of fluid particles.  Each fluid particle's volume
    m/rho is dx^2 at the start (psph.cases.geometry), so the water is
    n_fluid dx^2 (the block less the lattice cells inside the body's start
    outline); at rest it and the area the floating body displaces, M/rho0
    (Archimedes), lie below the level across the whole tank width W:
        level = (n_fluid dx^2 + M/rho0) / W.
    The seed's case starts at its floating draft (on the lattice), so its
    level is water_depth; a body that starts higher, lower or heavier (e.g.
    dropped) moves the level."""
    b = cfg["body"]
    water = n_fluid * cfg["numerics"]["dx"] ** 2
    return (water + b["mass"] / cfg["fluid"]["rho0"]) / cfg["tank"]["width"]


def fluid_count(path: str | Path) -> int:
    """The run's number of fluid particles (constant), from its first frame."""
    first = next(frames(path, ("kind",)), None)
    if first is None:
        fail(f"{path}: no frames in /frames")
    return int(np.count_nonzero(first["kind"] == 0))


def exact_equilibrium(cfg: dict, n_fluid: int):
    """The exact equilibrium for the body of a result file's config, at the
    level its ``n_fluid`` fluid particles settle to (:func:`settled_waterline`)."""
    from psph.exact import floating_equilibrium

    b = cfg["body"]
    x0, x1 = b["x_centre"] - b["width"] / 2, b["x_centre"] + b["width"] / 2
    y0, y1 = b["y_centre"] - b["height"] / 2, b["y_centre"] + b["height"] / 2
    polygon = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    cg = np.array([b["x_centre"] + b["cg_offset"], b["y_centre"]])
    return floating_equilibrium(polygon, b["mass"], cg, rho0=cfg["fluid"]["rho0"],
                                theta0=0.0, waterline=settled_waterline(cfg, n_fluid))


def final_errors(path: str | Path, last: float = 1.0, at: float | None = None) -> dict:
    """Heel [deg] and CG height [m] errors against the exact equilibrium, at
    the last record (or the last one at or before time ``at``), and their
    means over the ``last`` seconds up to it."""
    cfg = read_config(path)
    eq = exact_equilibrium(cfg, fluid_count(path))
    b = series(path, "body")
    t, theta, yg = b["time"], b["theta"], b["cg"][:, 1]
    if at is not None:
        keep = t <= at + 1e-9
        t, theta, yg = t[keep], theta[keep], yg[keep]
    tail = t >= t[-1] - last
    return {"time": float(t[-1]), "exact_theta_deg": math.degrees(eq.theta), "exact_yg": float(eq.cg[1]),
            "theta_err_deg": math.degrees(theta[-1] - eq.theta),
            "yg_err": float(yg[-1] - eq.cg[1]),
            "theta_err_deg_mean": math.degrees(float(np.mean(theta[tail])) - eq.theta),
            "yg_err_mean": float(np.mean(yg[tail]) - eq.cg[1])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("result")
    ap.add_argument("--png", default=None)
    args = ap.parse_args()
    args.result = checked_result(args.result, ("floating_body",))
    e = final_errors(args.result)
    print(f"exact equilibrium: heel {e['exact_theta_deg']:.3f} deg, CG height {e['exact_yg']:.5f} L (L = 1 m)")
    print(f"at t = {e['time']:.3f} s: heel error {e['theta_err_deg']:+.3f} deg, CG height error "
          f"{e['yg_err']:+.5f} L; mean of the last second: {e['theta_err_deg_mean']:+.3f} deg, "
          f"{e['yg_err_mean']:+.5f} L")
    cfg = read_config(args.result)
    b = series(args.result, "body")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
    a1.plot(b["time"], b["cg"][:, 1], label="psph")
    a1.axhline(e["exact_yg"], color="k", ls="--", label="exact equilibrium")
    a1.set_ylabel(r"CG height $y_G/L$")
    a1.legend()
    a1.grid(alpha=0.3)
    a2.plot(b["time"], np.degrees(b["theta"]), label="psph")
    a2.axhline(e["exact_theta_deg"], color="k", ls="--", label="exact equilibrium")
    a2.set_ylabel("heel angle [deg]")
    a2.set_xlabel("t [s]")
    a2.grid(alpha=0.3)
    a1.set_title(f"floating body, e = {cfg['body']['cg_offset']:g} L, dx = L/{1 / cfg['numerics']['dx']:.0f}, "
                 f"{cfg['density']['correction']}")
    savefig(fig, args.png or Path(args.result).with_name("floating_body.png"))


if __name__ == "__main__":
    run_script(main)
