"""Tank geometry (psph.cases.geometry): the wall lattice around a tank, the
box the cell lattice must cover, and what each case builds: the water it
was given, at the exact hydrostatic state, with dense unique gids."""
import math

import numpy as np
import pytest

from physics_runs import case_config
from psph import cases
from psph.cases.geometry import hydrostatic_density, tank_walls, wall_layers
from psph.errors import ConfigError
from psph.exact import hydrostatic_pressure
from psph.physics.fluid import FLUID, eos_pressure


def test_walls_fill_the_band_around_the_tank():
    """Every lattice site of the band `layers` deep beside and below the tank
    (corners included, up to the wall height) holds exactly one wall particle."""
    W, H, dx, layers = 0.5, 0.3, 0.01, 3
    x, y = tank_walls(W, H, dx, layers)
    i, j = np.round(x / dx - 0.5).astype(int), np.round(y / dx - 0.5).astype(int)
    np.testing.assert_allclose(x, (i + 0.5) * dx, atol=1e-12)  # on the fluid's lattice
    np.testing.assert_allclose(y, (j + 0.5) * dx, atol=1e-12)
    nx, ny = round(W / dx), round(H / dx)
    ii, jj = np.meshgrid(np.arange(-layers, nx + layers), np.arange(-layers, ny), indexing="ij")
    band = ~((ii >= 0) & (ii < nx) & (jj >= 0))
    assert sorted(zip(i.tolist(), j.tolist())) == sorted(zip(ii[band].tolist(), jj[band].tolist()))


def test_dam_break_walls_and_lattice():
    """Walls 8a high (the run-up jet stays below them, tests/test_density_physics.py);
    the lattice covers the walls and reaches twice their height."""
    cfg = case_config("dam_break")
    setup = cases.get("dam_break").build(cfg)
    t, dx = cfg.tank, cfg.numerics.dx
    layers = wall_layers(cfg)
    assert t.height == pytest.approx(8 * t.water_width)
    walls = setup.particles.kind != 0
    assert setup.particles.y[walls].max() == pytest.approx(t.height - 0.5 * dx)
    assert setup.box == pytest.approx((-layers * dx, t.width + layers * dx, -layers * dx, 2 * t.height))


@pytest.mark.parametrize("name, sections", [("hydrostatic", {}), ("dam_break", {}),
                                            ("dam_break", {"gate": {"speed": 1.0}}),
                                            ("floating_body", {})])
def test_built_gids_are_dense_and_unique(name, sections):
    """Each particle's gid is its row in the output frames: a repeated gid
    (a body numbered from 0 again) left rows unwritten and overwrote others."""
    p = cases.get(name).build(case_config(name, **sections)).particles
    assert np.array_equal(np.sort(p.gid), np.arange(p.n))


def block_holds(cfg, width, depth):
    """The fluid built for ``cfg`` fills width x depth: N dx^2 = width depth,
    its outermost particles half a spacing inside."""
    p = cases.get(cfg.case).build(cfg).particles
    dx, fluid = cfg.numerics.dx, p.kind == FLUID
    assert fluid.sum() * dx * dx == pytest.approx(width * depth, rel=1e-12)
    assert p.x[fluid].max() == pytest.approx(width - 0.5 * dx, abs=1e-12)
    assert p.y[fluid].max() == pytest.approx(depth - 0.5 * dx, abs=1e-12)


def test_a_depth_whose_quotient_rounds_below_a_whole_number_is_filled():
    """1.2 / 0.025 = 47.99999999999999, a whole number of spacings for the
    config's check: 48 rows, not 47 (truncating would leave water out that
    the exact solution counts)."""
    assert 1.2 / 0.025 < 48
    cfg = case_config("hydrostatic", tank={"height": 1.5, "water_depth": 1.2})
    block_holds(cfg, cfg.tank.water_width, 1.2)


def test_the_hydrostatic_water_block_has_the_configured_width():
    cfg = case_config("hydrostatic", tank={"water_width": 0.5})
    assert cfg.tank.water_width < cfg.tank.width
    block_holds(cfg, 0.5, cfg.tank.water_depth)


@pytest.mark.parametrize("gamma", [7.0, 1.5])
def test_the_initial_pressure_is_the_exact_hydrostatic_one(gamma):
    """The built density, through the Tait EOS of the run's gamma, gives
    p = rho0 g (H - y) at every fluid particle (to round-off)."""
    cfg = case_config("hydrostatic", fluid={"gamma": gamma})
    p = cases.get("hydrostatic").build(cfg).particles
    pressure = np.empty(p.n)
    eos_pressure(p.rho, p.kind, cfg.fluid.rho0, cfg.tait_b, cfg.fluid.gamma, pressure)
    fluid = p.kind == FLUID
    exact = hydrostatic_pressure(p.y[fluid], cfg.tank.water_depth, cfg.fluid.rho0, cfg.fluid.gravity)
    scale = cfg.fluid.rho0 * cfg.fluid.gravity * cfg.tank.water_depth
    assert np.abs(pressure[fluid] - exact).max() < 1e-12 * scale


@pytest.mark.parametrize("body, words", [
    ({"height": 0.075, "mass": 50.0}, "at least 4 particles across"),  # 3 spacings
    ({"y_centre": 1.9}, "inside the tank"),  # its top at 2.1 m, above the 2 m tank
    ({"cg_offset": -0.4}, "half-width"),  # the CG on the body's left side
    ({"height": 0.4375}, r"body\.height = 0\.4375 is 17\.5000 spacings"),
])
def test_a_floating_body_breaking_a_rule_is_refused(body, words):
    with pytest.raises(ConfigError, match=words):
        cases.get("floating_body").build(case_config("floating_body", body=body))


class _WithoutNumpysPower(np.ndarray):
    """An array whose numpy power (``**``) refuses: numpy picks its float64
    power by the CPU (its own SIMD code on one with AVX-512, whose last bits
    differ from libm's), which would make the start state CPU-dependent."""

    def __pow__(self, other):
        raise AssertionError("the start density used numpy's power")


def test_the_start_density_takes_libms_power_bit_for_bit():
    cfg = case_config("hydrostatic")
    y = np.linspace(0.0, cfg.tank.water_depth, 257)
    rho = hydrostatic_density(y.view(_WithoutNumpysPower), cfg.tank.water_depth, cfg)
    f = cfg.fluid
    libm = [f.rho0 * math.pow(1.0 + f.rho0 * f.gravity * (cfg.tank.water_depth - v) / cfg.tait_b,
                              1.0 / f.gamma) for v in y]
    assert np.asarray(rho).tolist() == libm
