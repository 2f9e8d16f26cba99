#!/usr/bin/env python3
"""Dam-break surge front against Koshizuka & Oka (1996).

    python postproc/dam_break.py RESULT.h5 [--png F] [--csv F] [--tmax 2.7] [--reference CSV]

The front is the largest x of any fluid particle plus half a spacing (the
particle's own extent, so that X = 1 at T = 0), in units of the column
width a; time is T = t sqrt(2 g / a).  Prints the largest deviation from
the reference points with T <= tmax (before the front reaches the far wall).
As supplementary information it also prints that deviation with the front
taken where the layer is at least 0.05, 0.1 and 0.15 a deep, to show how much
of the deviation a thin leading tongue accounts for.

``--reference`` compares with another T,X CSV (same columns and comment
lines as the default, the Koshizuka & Oka file postproc/data/, a copy of
../shared/data/), e.g. a digitised
Martin & Moyce (1952) curve.

It also prints, as supplementary information (it is not the comparison the
deviation above makes), the single time offset of the run against the data
that minimises that deviation: the experiment's column was released by
removing a gate, which takes a time the paper does not give, so
comparisons in the literature often shift one curve in time.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import (REFERENCE_DAM_BREAK, checked_result, checked_time, fail, frames,  # noqa: E402
                    read_config, read_tx_csv, run_script, savefig, writing)


def front_position(x: np.ndarray, dx: float, min_depth: int = 1) -> float:
    """x of the foremost fluid particle whose vertical strip |x' - x| < dx/2
    holds at least ``min_depth`` fluid particles (itself included), plus half
    a spacing.  ``min_depth = 1`` is the largest x plus dx/2; a larger one
    ignores a tongue thinner than ``min_depth`` particles, which a camera
    may not see."""
    xs = np.sort(x)
    depth = (np.searchsorted(xs, xs + 0.5 * dx, side="left")
             - np.searchsorted(xs, xs - 0.5 * dx, side="right"))
    deep = xs[depth >= min_depth]
    if deep.size == 0:
        raise ValueError(f"no strip of the fluid is {min_depth} particles deep")
    return float(deep.max() + 0.5 * dx)


def surge_front(path: str | Path, min_depth: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """(T, X) of every frame; the front as :func:`front_position` finds it."""
    cfg = read_config(path)
    a = cfg["tank"]["water_width"]
    g = cfg["fluid"]["gravity"]
    dx = cfg["numerics"]["dx"]
    ts, xs = [], []
    for fr in frames(path, ("kind", "x")):
        fluid = fr["kind"] == 0
        ts.append(fr["time"] * math.sqrt(2.0 * g / a))
        xs.append(front_position(fr["x"][fluid, 0], dx, min_depth) / a)
    return np.array(ts), np.array(xs)


def reference(path: str | Path = REFERENCE_DAM_BREAK) -> tuple[np.ndarray, np.ndarray]:
    """(T, X) of the reference front (default: Koshizuka & Oka 1996)."""
    return read_tx_csv(path)


def _points_up_to(rt: np.ndarray, tmax: float) -> np.ndarray:
    """The mask of the reference points with T <= tmax; none is bad input."""
    keep = rt <= tmax
    if not keep.any():
        fail(f"no reference point with T <= {tmax:g} (the first is at T = {rt.min():g})")
    return keep


def check_covers(T: np.ndarray, tmax: float, ref: tuple[np.ndarray, np.ndarray],
                 label: str = "the run") -> np.ndarray:
    """The mask of the reference points with T <= tmax; a run that starts
    after the first of them or ends before the last is bad input (call it
    before any output: np.interp would hold its end values)."""
    rt = ref[0]
    keep = _points_up_to(rt, tmax)
    if T.min() > rt[keep].min():
        fail(f"{label} starts at T = {T.min():.3f}, after T = {rt[keep].min():.3f} "
             f"(the first reference point)")
    if T.max() < rt[keep].max():
        fail(f"{label} ends at T = {T.max():.3f}, before T = {rt[keep].max():.3f} "
             f"(the last reference point with T <= {tmax:g})")
    return keep


def max_deviation(T: np.ndarray, X: np.ndarray, tmax: float = 2.7,
                  ref: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[float, float]:
    """Largest |X_sim - X_ref| over the reference points with T <= tmax,
    the simulation interpolated linearly in T.  Returns (deviation, at T)."""
    rt, rx = ref if ref is not None else reference()
    keep = check_covers(T, tmax, (rt, rx))
    dev = np.abs(np.interp(rt[keep], T, X) - rx[keep])
    k = int(np.argmax(dev))
    return float(dev[k]), float(rt[keep][k])


def best_time_shift(T: np.ndarray, X: np.ndarray, tmax: float = 2.7,
                    ref: tuple[np.ndarray, np.ndarray] | None = None,
                    largest: float = 1.0, step: float = 0.005) -> tuple[float, float]:
    """The delay s in [0, largest] (a grid of ``step``) of the run against
    the reference that minimises max |X_sim(T_ref - s) - X_ref| over the
    reference points with T_ref <= tmax; before its start (T < 0) the run's
    front is at rest at X = X_sim(0).  Returns (s, that deviation)."""
    rt, rx = ref if ref is not None else reference()
    keep = _points_up_to(rt, tmax)
    best = (0.0, math.inf)
    for s in np.arange(0.0, largest + 0.5 * step, step):
        dev = float(np.abs(np.interp(rt[keep] - s, T, X, left=X[0]) - rx[keep]).max())
        if dev < best[1]:
            best = (float(s), dev)
    return best


def print_depth_sensitivity(res: Path, tmax: float, ref: tuple[np.ndarray, np.ndarray],
                            per_a: float) -> None:
    """Supplementary: the deviation with the front taken where the layer is
    at least 0.05, 0.1 and 0.15 a deep (``per_a`` = a / dx particles per a),
    to show how much of it a thin leading tongue accounts for."""
    for depth in (0.05, 0.1, 0.15):
        k = max(1, round(depth * per_a))
        dev, at = max_deviation(*surge_front(res, k), tmax, ref)
        print(f"supplementary: front where the layer is >= {depth:.2f} a deep ({k} particles): "
              f"max |X - X_ref| for T <= {tmax}: {dev:.4f} (at T = {at:.3f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("result")
    ap.add_argument("--png", default=None)
    ap.add_argument("--csv", default=None)
    ap.add_argument("--tmax", type=float, default=2.7)
    ap.add_argument("--reference", default=str(REFERENCE_DAM_BREAK),
                    help="T,X CSV of the reference front (default: Koshizuka & Oka 1996)")
    args = ap.parse_args()
    checked_time("--tmax", args.tmax)
    res = checked_result(args.result, ("dam_break",))
    rt, rx = reference(args.reference)
    T, X = surge_front(res)
    check_covers(T, args.tmax, (rt, rx))  # before the CSV: a refused run writes nothing
    csv = Path(args.csv) if args.csv else res.with_name("surge_front.csv")
    with writing(csv):
        np.savetxt(csv, np.stack([T, X], axis=1), delimiter=",", header="T,X", comments="")
    print(f"wrote {csv}")
    dev, at = max_deviation(T, X, args.tmax, (rt, rx))
    print(f"max |X - X_ref| for T <= {args.tmax}: {dev:.4f} (at T = {at:.3f})")
    cfg = read_config(res)
    a, g = cfg["tank"]["water_width"], cfg["fluid"]["gravity"]
    shift, dev_shifted = best_time_shift(T, X, args.tmax, (rt, rx))
    print(f"supplementary: with the run delayed by the best single offset dT = {shift:.3f} "
          f"(t = {1e3 * shift / math.sqrt(2 * g / a):.1f} ms), max |X - X_ref| for "
          f"T <= {args.tmax}: {dev_shifted:.4f}")
    print_depth_sensitivity(res, args.tmax, (rt, rx), a / cfg["numerics"]["dx"])
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(T, X, "-", label="psph")
    label = ("Koshizuka & Oka 1996" if Path(args.reference) == Path(REFERENCE_DAM_BREAK)
             else Path(args.reference).stem)
    ax.plot(rt, rx, "o", mfc="none", label=label)
    ax.set_xlabel(r"$T = t\sqrt{2g/a}$")
    ax.set_ylabel(r"$X = x_{front}/a$")
    ax.set_xlim(0, max(3.2, min(T.max(), 6)))
    ax.set_ylim(1, 4.2)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(f"dam break, dx = a/{a / cfg['numerics']['dx']:.0f}")
    savefig(fig, args.png or res.with_name("surge_front.png"))


if __name__ == "__main__":
    run_script(main)
