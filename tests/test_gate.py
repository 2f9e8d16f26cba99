"""The dam break's gate (gate.speed > 0): a plate of body particles that
holds the column and is lifted at a constant speed, as in the experiments."""
import h5py
import numpy as np
import pytest

from physics_runs import case_config, run
from psph import cases
from psph.cases.dam_break import gate_outline
from psph.cases.geometry import wall_layers
from psph.errors import ConfigError
from psph.io.hdf5 import read_series
from psph.physics.fluid import BODY, FLUID

SPEED = 1.0  # m/s: the gate clears the column (2a + its thickness) at t = 0.3 s


@pytest.fixture(scope="module")
def lifted(tmp_path_factory):
    """The first 0.1 s at dx = a/20: the gate rises by 0.1 m, a third of the column."""
    cfg = case_config("dam_break", gate={"speed": SPEED}, numerics={"dx": 0.146 / 20},
                      run={"end_time": 0.1}, output={"interval": 0.01})
    return cfg, run(cfg, tmp_path_factory.mktemp("gate"))


def test_the_gate_plate_stands_against_the_column(lifted):
    """Body particles on the fluid's lattice fill the plate: the column's
    width to that plus the walls' thickness, from the bed to one thickness
    above the water; their body-frame offsets are taken about its centre."""
    cfg, _ = lifted
    setup = cases.get("dam_break").build(cfg)
    p, dx = setup.particles, cfg.numerics.dx
    x0, x1, y0, y1 = gate_outline(cfg)
    gate = p.kind == BODY
    assert (x0, y0) == (cfg.tank.water_width, 0.0)
    assert gate.sum() == round((x1 - x0) / dx) * round((y1 - y0) / dx)
    assert np.all((p.x[gate] > x0) & (p.x[gate] < x1) & (p.y[gate] > y0) & (p.y[gate] < y1))
    rigid, state = setup.bodies[0]
    assert rigid.fixed and (state.vx, state.vy, state.omega) == (0.0, SPEED, 0.0)
    np.testing.assert_allclose(p.x[gate] - p.bx[gate], state.x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(p.y[gate] - p.by[gate], state.y, rtol=0, atol=1e-15)
    assert np.all(p.x[p.kind == FLUID] < x0)


def test_the_gate_rises_at_its_speed(lifted):
    """The fluid does not move the gate: its CG goes up at exactly gate.speed
    (y_G(t) = y_G(0) + speed t, to the round-off of summing the steps' dt),
    it neither drifts sideways nor turns, while the water pushes on it."""
    cfg, result = lifted
    b = read_series(result, "body")
    assert b["time"][-1] == pytest.approx(cfg.run.end_time)
    np.testing.assert_allclose(b["cg"][:, 1] - b["cg"][0, 1], SPEED * b["time"], rtol=0, atol=1e-12)
    assert np.all(b["cg"][:, 0] == b["cg"][0, 0])
    assert np.all(b["theta"] == 0.0) and np.all(b["omega"] == 0.0)
    assert np.all(b["v"] == [0.0, SPEED])
    assert b["force"][0, 0] > 0  # the column pushes it towards the dry side


def test_water_leaves_only_under_the_gate(lifted):
    """No fluid particle passes through the plate: in every frame, each one
    between its faces lies below its lower edge (at speed * t).  Without the
    gate the column's right face runs through that band at once."""
    cfg, result = lifted
    x0, x1, _, _ = gate_outline(cfg)
    below = 0
    with h5py.File(result, "r") as f:
        for frame in f["frames"].values():
            bottom = SPEED * frame.attrs["time"]
            fluid = frame["kind"][:] == FLUID
            x, y = frame["x"][fluid, 0], frame["x"][fluid, 1]
            between = (x > x0) & (x < x1)
            assert np.all(y[between] < bottom), frame.attrs["time"]
            below += int(between.sum())
    assert below > 0  # and water does flow out beneath it


def test_a_held_gate_carries_the_hydrostatic_thrust(tmp_path):
    """A gate that hardly moves (1 nm/s) holds the column in hydrostatic
    equilibrium: the fluid's horizontal force on it is the thrust
    rho0 g H^2 / 2 of water H = 2a deep, and the vertical one vanishes
    against it.  Bound: dx/(2H), the error a surface misplaced by a quarter
    spacing would make (measured at a/40: -0.43%, at a/20: -0.96%)."""
    cfg = case_config("dam_break", gate={"speed": 1e-9}, run={"end_time": 0.3},
                      output={"interval": 0.05})
    b = read_series(run(cfg, tmp_path), "body")
    depth = cfg.tank.water_depth
    thrust = 0.5 * cfg.fluid.rho0 * cfg.fluid.gravity * depth * depth
    settled = b["time"] >= 0.1  # after the first acoustic transients
    fx, fy = b["force"][settled, 0].mean(), b["force"][settled, 1].mean()
    print(f"F_x / (rho0 g H^2 / 2) - 1 = {fx / thrust - 1:+.5f}, F_y / thrust = {fy / thrust:+.2e}")
    assert fx == pytest.approx(thrust, rel=cfg.numerics.dx / (2 * depth))
    assert abs(fy) < 1e-3 * thrust


def test_a_gate_that_would_leave_the_domain_is_refused():
    with pytest.raises(ConfigError, match=r"gate\.speed = 5 m/s .*above the domain"):
        cases.get("dam_break").build(case_config("dam_break", gate={"speed": 5.0}))
    with pytest.raises(ConfigError, match=r"tank\.water_width .*no room for the gate"):
        cases.get("dam_break").build(case_config("dam_break", gate={"speed": 1.0},
                                                 tank={"water_width": 159 * 0.146 / 40}))


def test_without_a_gate_there_is_no_body():
    setup = cases.get("dam_break").build(case_config("dam_break"))
    assert setup.bodies == () and not np.any(setup.particles.kind == BODY)


def test_the_gate_is_one_thickness_above_the_water_and_its_cg_is_its_centroid():
    """The plate is as thick as the walls and reaches one thickness above
    the water; its body state (the reported /bodies position) is the mean
    of its particles."""
    cfg = case_config("dam_break", gate={"speed": SPEED})
    setup = cases.get("dam_break").build(cfg)
    x0, x1, y0, y1 = gate_outline(cfg)
    assert x1 - x0 == pytest.approx(wall_layers(cfg) * cfg.numerics.dx)
    assert y1 - cfg.tank.water_depth == pytest.approx(x1 - x0)
    gate = setup.particles.kind == BODY
    _, state = setup.bodies[0]
    assert state.x == pytest.approx(setup.particles.x[gate].mean(), abs=1e-12)
    assert state.y == pytest.approx(setup.particles.y[gate].mean(), abs=1e-12)


def test_a_gate_may_rise_above_the_walls_but_not_out_of_the_domain():
    """The cell lattice reaches twice the walls' height: a gate ending at
    1.5 times their height is accepted, one ending past the lattice is not."""
    cfg = case_config("dam_break")
    top, height, end = gate_outline(cfg)[3], cfg.tank.height, cfg.run.end_time
    cases.get("dam_break").build(case_config("dam_break", gate={"speed": (1.5 * height - top) / end}))
    too_fast = 1.01 * (2.0 * height - top) / end
    with pytest.raises(ConfigError, match="above the domain"):
        cases.get("dam_break").build(case_config("dam_break", gate={"speed": too_fast}))


def test_the_front_of_a_gated_column_starts_at_the_column(lifted):
    """postproc/dam_break.py measures the water's front, not the plate's:
    X = 1 at T = 0."""
    from dam_break import surge_front

    _, result = lifted
    T, X = surge_front(result)
    assert T[0] == 0.0 and X[0] == pytest.approx(1.0, abs=1e-12)
