#!/usr/bin/env python3
"""Surge fronts of several dam-break runs against Koshizuka & Oka (1996).

    python postproc/front_comparison.py LABEL=RUN [LABEL=RUN ...] [--png F] [--tmax 2.7]

RUN is a psph result file (.h5; the front as postproc/dam_break.py
measures it) or a CSV of T,X (lines starting with # are comments), e.g.
the PySPH fronts in docs/pysph_dam_break/.  Prints a Markdown table: for
each run the largest deviation from the reference points with T <= tmax
(and where), the front's speed dX/dT between the reference points at
T = 1.537 and 2.719 (the data's own: 0.94), and the deviation after the
best single time delay (supplementary, as in dam_break.py).  Writes the
fronts over the data as a PNG.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import checked_result, checked_time, fail, read_tx_csv, run_script, savefig  # noqa: E402
from dam_break import (best_time_shift, check_covers, max_deviation, reference,  # noqa: E402
                       surge_front)

SPEED_WINDOW = (1.537, 2.719)  # reference points between which the front speed is taken


def read_front(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(T, X) of a psph result file or of a T,X CSV file."""
    path = Path(path)
    if path.suffix == ".h5":
        return surge_front(checked_result(path, ("dam_break",)))
    return read_tx_csv(path)


def front_speed(T: np.ndarray, X: np.ndarray, window: tuple[float, float] = SPEED_WINDOW
                ) -> float:
    """dX/dT between the two times of ``window`` (the run interpolated linearly)."""
    t0, t1 = window
    return float((np.interp(t1, T, X) - np.interp(t0, T, X)) / (t1 - t0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="LABEL=PATH")
    ap.add_argument("--png", default="front_comparison.png")
    ap.add_argument("--tmax", type=float, default=2.7)
    args = ap.parse_args()
    checked_time("--tmax", args.tmax)
    ref = reference()
    fronts = []
    for spec in args.runs:  # all read before any output: a bad one stops the script at once
        label, sep, path = spec.partition("=")
        if not sep:
            fail(f"{spec}: expected LABEL=PATH")
        T, X = read_front(path)
        check_covers(T, args.tmax, ref, label=f"{label} ({path})")
        fronts.append((label, T, X))
    print("| run | max deviation, T <= %g | at T | dX/dT, T = %.3f-%.3f | after the best delay |"
          % (args.tmax, *SPEED_WINDOW))
    print("|---|---|---|---|---|")
    print(f"| Koshizuka & Oka data | | | {front_speed(*ref):.2f} | |")
    for label, T, X in fronts:
        dev, at = max_deviation(T, X, args.tmax, ref)
        shift, shifted = best_time_shift(T, X, args.tmax, ref)
        speed = (f"{front_speed(T, X):.2f}" if T.max() >= SPEED_WINDOW[1]
                 else f"(run ends at T = {T.max():.2f})")
        print(f"| {label} | {dev:.3f} a | {at:.3f} | {speed} | {shifted:.3f} a (dT = {shift:.3f}) |")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for label, T, X in fronts:  # psph's runs solid and thick, the others dashed
        own = label.startswith("psph")
        ax.plot(T, X, "-" if own else "--", lw=2.0 if own else 1.0, label=label)
    ax.plot(*ref, "ko", mfc="none", label="Koshizuka & Oka 1996")
    ax.set_xlabel(r"$T = t\sqrt{2g/a}$")
    ax.set_ylabel(r"$X = x_{front}/a$")
    ax.set_xlim(0, 3.2)
    ax.set_ylim(1, 4.2)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    savefig(fig, args.png)


if __name__ == "__main__":
    run_script(main)
