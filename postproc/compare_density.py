#!/usr/bin/env python3
"""The density-correction study: reads the result files written by
run/compare_density and writes docs/density_correction.md with its plots.

    python postproc/compare_density.py STUDY_DIR [--doc docs/density_correction.md]

STUDY_DIR holds hydro_<label>/result.h5 and dam_<label>/result.h5 runs.
Hydrostatic: RMS and max of p - rho0 g (H - y) over the fluid in the last
second of the run (relative to rho0 g H), volume drift sum(m/rho).  Dam
break: pressure at a probe on the right wall (x = W - dx/2... the kernel
average of the fluid pressures within 2h of (W, probe_y)), its noise (RMS of
the signal minus its 5-sample running mean after the impact), the surge
front against Koshizuka & Oka; and the cost per step of each correction from
STUDY_DIR/cost.json (psph.bench --variant, one run at a time).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import (check_reached_end, checked_result, frames, read_config, series,  # noqa: E402
                    run_script, study_arguments, study_setting)
from dam_break import max_deviation, surge_front  # noqa: E402

PROBE_Y_OVER_A = 0.2  # probe height on the right wall, in units of a


def blow_up_time(path: Path) -> float | None:
    """The time of the last good state if the run stopped on a blow-up
    (its folder holds the blow-up dump), else None."""
    dump = path.parent / "blowup.h5"
    if not dump.exists():
        return None
    with h5py.File(dump, "r") as f:
        return float(f.attrs["time"])


def hydro_metrics(path: Path) -> dict:
    failed = blow_up_time(path)
    if failed is not None:
        return {"failed": failed}
    cfg = read_config(path)
    rho0, g, H = cfg["fluid"]["rho0"], cfg["fluid"]["gravity"], cfg["tank"]["water_depth"]
    t_end = cfg["run"]["end_time"]
    # e.g. a run stopped early and not continued: its last second is not there
    check_reached_end(path, "the errors are taken over its last second")
    errs = []
    for fr in frames(path, ("kind", "x", "p")):
        if fr["time"] < t_end - 1.0 - 1e-9:
            continue
        fl = fr["kind"] == 0
        errs.append((fr["p"][fl] - rho0 * g * (H - fr["x"][fl, 1])) / (rho0 * g * H))
    e = np.concatenate(errs)
    d = series(path, "diagnostics")
    return {"rms": float(np.sqrt(np.mean(e**2))), "max": float(np.max(np.abs(e))),
            "volume_drift": float(d["volume"][-1] / d["volume"][0] - 1.0)}


def probe_history(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(T, p) at the probe: Shepard (kernel-weighted) mean of fluid pressures,
    with Wendland C2 weights for every run (one instrument for all of them,
    whichever kernel a run used)."""
    cfg = read_config(path)
    a, g, W = cfg["tank"]["water_width"], cfg["fluid"]["gravity"], cfg["tank"]["width"]
    h = cfg["numerics"]["h_factor"] * cfg["numerics"]["dx"]
    px, py = W, PROBE_Y_OVER_A * a
    ts, ps = [], []
    for fr in frames(path, ("kind", "x", "p")):
        fl = fr["kind"] == 0
        r = np.hypot(fr["x"][fl, 0] - px, fr["x"][fl, 1] - py) / h
        w = np.where(r < 2, (1 - r / 2) ** 4 * (2 * r + 1), 0.0)
        ts.append(fr["time"] * math.sqrt(2 * g / a))
        ps.append(float(np.sum(w * fr["p"][fl]) / np.sum(w)) if w.sum() > 0 else 0.0)
    return np.array(ts), np.array(ps)


def noise(T: np.ndarray, p: np.ndarray, after: float) -> float:
    keep = T >= after
    sig = p[keep]
    if sig.size < 7:
        return float("nan")
    smooth = np.convolve(sig, np.ones(5) / 5, mode="same")
    return float(np.sqrt(np.mean((sig - smooth)[2:-2] ** 2)))


def cost_rows(path: Path) -> list[str]:
    """The cost section from the benchmark of the corrections (psph.bench
    --variant, written by run/compare_density): the study's own runs share
    the machine two at a time, so their wall times are not a fair cost."""
    if not path.exists():
        return []
    import json
    cost = json.loads(path.read_text())
    first = next(iter(cost.values()))
    out = ["## Cost per step", "",
           f"Dam break with {first['n']} particles, {first['steps']} steps on one rank, each run alone "
           f"(`python -m psph.bench --variant`), {len(first['all_loop_s'])} interleaved runs per "
           "correction: the fastest (the least disturbed by the VM) and the median.", "",
           "| correction | overrides | us per particle-step, fastest | median | fastest relative to the first |",
           "|---|---|---|---|---|"]
    for label, c in cost.items():
        out.append(f"| {label} | `{' '.join(c['overrides'])}` | {c['us_per_particle_step']:.3f} | "
                   f"{c['median_us_per_particle_step']:.3f} | {c['relative']:.2f} |")
    return out + [""]


def main() -> None:
    study, doc = study_arguments(__doc__, "density_correction.md", ("hydro_*/result.h5", "dam_*/result.h5"))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hydro_paths = [checked_result(p, ("hydrostatic",)) for p in sorted(study.glob("hydro_*/result.h5"))]
    dam_paths = [checked_result(p, ("dam_break",)) for p in sorted(study.glob("dam_*/result.h5"))]
    hydro = {p.parent.name[6:]: hydro_metrics(p) for p in hydro_paths}
    hydro_dx = study_setting(hydro_paths, "numerics.dx", lambda c: c["numerics"]["dx"])
    hydro_end = study_setting(hydro_paths, "run.end_time", lambda c: c["run"]["end_time"])
    dam_a_over_dx = study_setting(dam_paths, "tank.water_width / numerics.dx",
                                  lambda c: round(c["tank"]["water_width"] / c["numerics"]["dx"]))
    dam_end_T = study_setting(dam_paths, "the end time T = t sqrt(2g/a)", lambda c: round(
        c["run"]["end_time"] * math.sqrt(2.0 * c["fluid"]["gravity"] / c["tank"]["water_width"]), 1))
    dams = {p.parent.name[4:]: p for p in dam_paths}
    lines = ["# Density correction study", "",
             "Generated by `run/compare_density` (this file and its figures are rewritten by it).", "",
             f"## Hydrostatic tank (dx = {hydro_dx:g} m, {hydro_end:g} s)", "",
             "Errors of p - rho0 g (H - y) over the fluid in the frames of the last second, relative to rho0 g H.", "",
             "| run | RMS | max | volume drift |", "|---|---|---|---|"]
    for label, m in hydro.items():
        if "failed" in m:
            lines.append(f"| {label} | blew up at t = {m['failed']:.2f} s | | |")
        else:
            lines.append(f"| {label} | {m['rms']:.4f} | {m['max']:.4f} | {m['volume_drift']:+.2e} |")
    fig, ax = plt.subplots(figsize=(6, 4))
    rows = ["", f"## Dam break (dx = a/{dam_a_over_dx}, to T = {dam_end_T:g})", "",
            f"Probe on the right wall at y = {PROBE_Y_OVER_A} a (Wendland C2 kernel mean of fluid pressures "
            "within 2h, whatever the run's kernel);"
            " noise = RMS of the probe signal minus its 5-frame running mean, after the impact (T >= 2.8).", "",
            "| run | probe noise [Pa] | max front deviation T <= 2.7 [a] | volume drift |",
            "|---|---|---|---|"]
    for label, path in dams.items():
        failed = blow_up_time(path)
        if failed is not None:
            rows.append(f"| {label} | blew up at t = {failed:.3f} s | | |")
            continue
        check_reached_end(path, "the probe's noise and the front are taken over the whole run")
        T, p = probe_history(path)
        ax.plot(T, p, lw=0.8, label=label)
        TT, XX = surge_front(path)
        dev, _ = max_deviation(TT, XX, 2.7)
        d = series(path, "diagnostics")
        rows.append(f"| {label} | {noise(T, p, 2.8):.1f} | {dev:.3f} | "
                    f"{d['volume'][-1] / d['volume'][0] - 1:+.2e} |")
    ax.set_xlabel(r"$T = t\sqrt{2g/a}$")
    ax.set_ylabel("probe pressure [Pa]")
    if ax.lines:  # every dam-break run may have blown up
        ax.legend()
    ax.grid(alpha=0.3)
    doc.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(doc.parent / "density_probe.png", dpi=110, bbox_inches="tight")
    lines += rows + ["", "![probe pressure](density_probe.png)", ""] + cost_rows(study / "cost.json")
    doc.write_text("\n".join(lines) + "\n")
    print(doc.read_text())


if __name__ == "__main__":
    run_script(main)
