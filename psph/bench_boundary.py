"""Measure ``parallel.boundary_weight``: the cost of a wall (or body)
particle relative to a fluid particle, which the strip cuts balance.

    python -m psph.bench_boundary [--dx 0.005] [--steps 150] [--rounds 9]

Whole time steps (everything one rank does per step) are timed on one rank
for hydrostatic tanks of different widths and depths at the same dx: narrow,
deep tanks are mostly wall, wide shallow ones mostly fluid.  The tanks are
1.2 times as high as the water, so part of each side wall is dry, as in the
dam break.  The tank shapes are run in turn, ``--rounds`` times, and each
shape's fastest round counts (the machine's speed drifts).  A least-squares
fit over the shapes

    t_step = c_step + c_fluid N_fluid + c_boundary N_boundary

gives the cost of each kind; boundary_weight = c_boundary / c_fluid.  The
fit's standard errors are printed with it.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from psph.config import Config
from psph.physics.fluid import FLUID
from psph.parallel.environment import set_mpi_io_defaults

# (water width, water depth) [m] of the tanks timed
TANKS = ((0.03, 2.0), (0.06, 2.0), (0.06, 1.0), (0.12, 2.0), (0.12, 0.5), (0.25, 1.5),
         (0.25, 0.25), (0.5, 1.0), (0.5, 0.3), (1.0, 0.5), (1.0, 0.15), (2.0, 0.1))


def tank_config(dx: float, width: float, depth: float) -> Config:
    from psph.__main__ import make_parser
    from psph.cli_config import config_from_args

    sets = [f"tank.width={width}", f"tank.water_width={width}", f"tank.height={1.2 * depth}",
            f"tank.water_depth={depth}"]
    argv = ["hydrostatic", "--dx", str(dx)] + [a for s in sets for a in ("--set", s)]
    return config_from_args(make_parser().parse_args(argv))


def time_steps(cfg: Config, steps: int) -> tuple[int, int, float]:
    """(fluid count, boundary count, seconds per step) of ``steps`` steps of
    ``cfg`` on one rank, after one untimed step."""
    from psph.parallel.comm import Comm
    from psph.runner import set_up
    from psph.solver import advance, initialise

    setup, dom, prm = set_up(cfg, Comm())
    state = initialise(dom, setup.particles, prm)
    advance(state, dom, prm, state.dt)
    t0 = time.perf_counter()
    for _ in range(steps):
        advance(state, dom, prm, state.dt)
    seconds = (time.perf_counter() - t0) / steps
    n_fluid = int(np.count_nonzero(state.owned.kind == FLUID))
    return n_fluid, state.owned.n - n_fluid, seconds


def fit_costs(rows: list[tuple[int, int, float]]) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares (c_step, c_fluid, c_boundary) of t = c_step + c_fluid
    N_fluid + c_boundary N_boundary, and their standard errors."""
    a = np.array([[1.0, nf, nb] for nf, nb, _ in rows])
    t = np.array([s for _, _, s in rows])
    coef, *_ = np.linalg.lstsq(a, t, rcond=None)
    resid = t - a @ coef
    cov = np.linalg.inv(a.T @ a) * (resid @ resid) / max(len(rows) - 3, 1)
    return coef, np.sqrt(np.diag(cov))


def main(argv: list[str] | None = None) -> None:
    from psph.bench import refuse_bad_input
    from psph.parallel.comm import Comm
    from psph.runner import warm_up

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dx", type=float, default=0.005, help="particle spacing [m]")
    ap.add_argument("--steps", type=int, default=150, help="timed steps per tank and round")
    ap.add_argument("--rounds", type=int, default=9,
                    help="rounds over all tanks; each tank's fastest counts")
    args = ap.parse_args(argv)
    configs = refuse_bad_input("psph.bench_boundary",
                               lambda: [tank_config(args.dx, w, d) for w, d in TANKS])
    warm_up(refuse_bad_input("psph.bench_boundary", Comm))  # MPI's world not the launcher's
    best: dict[int, tuple[int, int, float]] = {}
    for _ in range(args.rounds):
        for k, cfg in enumerate(configs):
            row = time_steps(cfg, args.steps)
            if k not in best or row[2] < best[k][2]:
                best[k] = row
    rows = [best[k] for k in range(len(TANKS))]
    for (w, d), (nf, nb, s) in zip(TANKS, rows):
        print(f"tank {w:.2f} x {d:.2f} m: {nf:6d} fluid, {nb:5d} boundary, {s * 1e3:.3f} ms/step")
    (c_step, c_fluid, c_boundary), err = fit_costs(rows)
    weight = c_boundary / c_fluid
    weight_err = weight * math.hypot(err[2] / c_boundary, err[1] / c_fluid)
    print(f"per particle-step: fluid {c_fluid * 1e9:.1f} +- {err[1] * 1e9:.1f} ns, boundary "
          f"{c_boundary * 1e9:.1f} +- {err[2] * 1e9:.1f} ns; per step {c_step * 1e6:.0f} "
          f"+- {err[0] * 1e6:.0f} us")
    print(f"boundary_weight = {weight:.2f} +- {weight_err:.2f}; configured default: "
          f"{configs[0].parallel.boundary_weight}")


if __name__ == "__main__":
    set_mpi_io_defaults()  # before mpi4py's import (MPI_Init)
    main()
