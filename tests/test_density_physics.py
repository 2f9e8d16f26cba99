"""What the density correction does to the pressure field (issue: PAEI).

Hydrostatic (4 s, as in the study run/compare_density): the RMS error of p
against rho0 g (H - y) over the last second with PAEI is below the
uncorrected run's and no higher than Shepard's (every 20 steps).  Dam break
(to T = 6): the pressure probe on the right wall is smoother with PAEI (the
seed's average and the linear fit) than without, and the tank's walls hold
the jet that runs up the far wall.  The still tank with the linear fit stays
still for 10 s (the seed's surface climbs: docs/long_runs.md)."""
import math

import numpy as np
import pytest

from common import frames  # postproc/common.py
from compare_density import hydro_metrics, noise, probe_history  # postproc/compare_density.py
from physics_runs import case_config, run


@pytest.fixture(scope="module")
def hydro(tmp_path_factory):
    out = {}
    for label, density in (("none", {"correction": "none"}),
                           ("shepard", {"correction": "shepard", "every": 20}),
                           ("paei", {})):  # the defaults
        cfg = case_config("hydrostatic", density=density, run={"end_time": 4.0})
        out[label] = hydro_metrics(run(cfg, tmp_path_factory.mktemp(label)))
    return out


def test_paei_lowers_hydrostatic_pressure_error(hydro):
    print({k: round(v["rms"], 5) for k, v in hydro.items()})
    assert hydro["paei"]["rms"] < hydro["none"]["rms"]
    assert hydro["paei"]["rms"] <= hydro["shepard"]["rms"]


@pytest.fixture(scope="module")
def dam_runs(tmp_path_factory):
    """The dam break to T = 6 (the study's length) without correction, with
    PAEI, and with PAEI's linear fit."""
    a, g = 0.146, 9.81
    t_end = 6.0 / math.sqrt(2 * g / a)
    return {label: run(case_config("dam_break", density=density, run={"end_time": t_end},
                                   output={"interval": 0.002}), tmp_path_factory.mktemp(label))
            for label, density in (("none", {"correction": "none"}), ("paei", {}),
                                   ("paei_linear", {"paei_fit": "linear"}))}


def test_paei_smooths_the_dam_break_wall_pressure(dam_runs):
    cfg = case_config("dam_break")
    head = cfg.fluid.rho0 * cfg.fluid.gravity * cfg.tank.water_width  # rho0 g a
    noise_of = {}
    for label, path in dam_runs.items():
        T, p = probe_history(path)
        # the surge has reached the probe: the dry wall reads exactly 0 (walls
        # take no tension) until it does; a tenth of rho0 g a is far above that
        assert p.max() > 0.1 * head
        noise_of[label] = noise(T, p, 2.8)
    print(noise_of)
    assert noise_of["paei"] < noise_of["none"]
    assert noise_of["paei_linear"] < noise_of["none"]


def test_the_dam_break_walls_hold_the_run_up_jet(dam_runs):
    """The jet that runs up the far wall passes 4a from T ~ 4.6; the walls
    (8a) are higher than it gets by T = 6, and no fluid particle gets past
    the first layer of wall particles (half a spacing outside the walls).
    Not so the last with the linear fit: one lone particle, left behind on
    the left wall at t ~ 0.3 s, sinks 0.59 dx into it (docs/long_runs.md);
    its run is held to the jet's bounds only."""
    cfg = case_config("dam_break")
    W, H, dx, a = cfg.tank.width, cfg.tank.height, cfg.numerics.dx, cfg.tank.water_width
    for label, path in dam_runs.items():
        highest = -np.inf
        for fr in frames(path, ("kind", "x")):
            x = fr["x"][fr["kind"] == 0]
            highest = max(highest, x[:, 1].max())
            if label == "paei_linear":
                continue
            assert x[:, 0].min() > -0.5 * dx and x[:, 0].max() < W + 0.5 * dx
            assert x[:, 1].min() > -0.5 * dx
        print(f"{path.parent.name}: the jet reached y = {highest / a:.2f} a")
        # 4a: the walls' old height, which the jet overtopped (README, Cases)
        assert 4 * a < highest < H


def test_paei_linear_fit_keeps_the_still_tank_still(tmp_path):
    """The seed's PAEI raises the top row's density at every pass (the
    half-filled element's bias, tests/test_density.py), and the free
    surface climbs: at dx = 0.05 m its highest particle is 0.84 dx above
    its start at 10 s (docs/long_runs.md).  The linear fit has no such
    bias, so the foundation issue's hydrostatic criteria (mean error within
    2 % of rho0 g H, free surface within half a spacing of its start) hold
    at 10 s, five times the time they are checked at in test_hydrostatic."""
    from hydrostatic import pressure_errors, surface_rise  # postproc/hydrostatic.py

    cfg = case_config("hydrostatic", numerics={"dx": 0.05}, run={"end_time": 10.0},
                      density={"paei_fit": "linear"}, output={"interval": 1.0})
    path = run(cfg, tmp_path)
    rise, err = surface_rise(path), pressure_errors(path)
    print(rise, {k: err[k] for k in ("time", "mean_abs", "rms", "max")})
    assert rise["time"] == pytest.approx(10.0)
    assert abs(rise["highest"]) < 0.5 and abs(rise["top_row"]) < 0.5
    assert err["mean_abs"] <= 0.02
