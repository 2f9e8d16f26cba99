"""Floating body: hydrostatic load on a held body, an upright body that must
stay upright, and the force/torque reduction (exact, rank-count independent)."""
import numpy as np
import pytest

from psph.io.hdf5 import read_series
from physics_runs import case_config, run


@pytest.mark.parametrize("offset", [0.0, 0.08])
def test_fixed_body_carries_its_displaced_weight(tmp_path, offset):
    """Archimedes: held in still water, the vertical fluid force is
    rho0 g A_submerged (A = 0.8 x 0.2 m^2), the horizontal one vanishes, and
    (the body and the water being symmetric about the body's centre) the
    torque about a CG shifted by e from the centre is -e F_y: buoyancy acts
    at the centre of buoyancy, e to the left of G."""
    cfg = case_config("floating_body", body={"fixed": True, "cg_offset": offset},
                      run={"end_time": 1.0})
    b = read_series(run(cfg, tmp_path), "body")
    exact = cfg.fluid.rho0 * cfg.fluid.gravity * cfg.body.width * (cfg.tank.water_depth - (cfg.body.y_centre - cfg.body.height / 2))
    settled = b["time"] >= 0.25  # after the first acoustic transients
    fy = b["force"][settled, 1].mean()
    print(f"F_y / (rho0 g A) - 1 = {fy / exact - 1:+.5f}, mean torque {b['torque'][settled].mean():.2e} N")
    # 1%: a sixth of dx/(2 draft) = 6%, the error a half-spacing misplaced
    # hull would make (measured at L/40: 0.13%, README)
    assert fy == pytest.approx(exact, rel=0.01)
    # the symmetric parts cancel to round-off (1e-9 of the load's moment)
    lever = exact * cfg.body.width
    assert np.max(np.abs(b["force"][:, 0])) < 1e-9 * exact
    assert np.max(np.abs(b["torque"] + offset * b["force"][:, 1])) < 1e-9 * lever
    assert np.all(b["cg"] == b["cg"][0]) and np.all(b["theta"] == 0.0)


def test_a_released_body_starts_with_the_load_of_the_same_body_held(tmp_path):
    """At t = 0 a released body is at rest, as a held one is: the first
    fluid load (the /body record at t = 0) must be the held body's, whose
    wall acceleration is zero by definition.  It once took the released
    body for falling freely (no load yet to lag: a_w = g), dropping the
    hydrostatic term from its particles' pressure: F_y 7% above the held
    body's at L/40, and the torque with it.  Equal to round-off: a_w is
    F/m + g = (-m g)/m + g, zero up to one rounding."""
    first = {}
    for fixed in (True, False):
        cfg = case_config("floating_body", body={"fixed": fixed}, run={"max_steps": 1})
        b = read_series(run(cfg, tmp_path / str(fixed)), "body")
        assert b["time"][0] == 0.0
        first[fixed] = (b["force"][0], b["torque"][0])
    scale = np.abs(first[True][0]).max()
    assert np.abs(first[False][0] - first[True][0]).max() < 1e-12 * scale
    assert abs(first[False][1] - first[True][1]) < 1e-12 * scale * cfg.body.width


def test_body_without_offset_stays_upright(tmp_path):
    """Body, tank and water are mirror-symmetric about the body's centre
    line, so only the summation order can turn or shift the body: round-off
    (1e-16 per operation over some 10^4 steps; measured 3e-14 rad).  Were
    the restoring moment's sign wrong, upright would be unstable and that
    round-off would grow (by e^10 over 2 s at sqrt(rho0 g A GM / I) = 5/s).
    The heave stays a fraction of dx = 0.025 m: the body starts at its exact
    draft (0.16 rho0 L^2 = rho0 x 0.8 x 0.2), only the lattice settles."""
    cfg = case_config("floating_body", body={"cg_offset": 0.0}, run={"end_time": 2.0})
    b = read_series(run(cfg, tmp_path), "body")
    assert np.max(np.abs(b["theta"])) < 1e-10
    assert np.max(np.abs(b["cg"][:, 0] - b["cg"][0, 0])) < 1e-12
    assert np.max(np.abs(b["cg"][:, 1] - b["cg"][0, 1])) < 0.2 * cfg.numerics.dx


def test_seed_case_reaches_the_exact_equilibrium(tmp_path):
    """The seed paper's case (e = 0.08 L, PAEI) at dx = L/30, run to its
    default end (20 s), ends within 1 degree of the exact heel and 0.005 L of
    the exact CG height (psph.exact; the default dx = L/40 is in the README)."""
    from floating_body import final_errors  # postproc/floating_body.py

    cfg = case_config("floating_body", numerics={"dx": 1 / 30})
    assert cfg.body.cg_offset == 0.08 and cfg.density.correction == "paei"
    result = run(cfg, tmp_path)
    e = final_errors(result)
    print(e)
    assert e["time"] == cfg.run.end_time
    mid = final_errors(result, at=10.0)  # the study's t = 10 s column
    assert 9.5 < mid["time"] <= 10.0 and mid["theta_err_deg"] != e["theta_err_deg"]
    assert abs(e["exact_theta_deg"] + 22.807) < 0.001  # heels towards the CG side
    assert abs(e["theta_err_deg"]) < 1.0
    assert abs(e["yg_err"]) < 0.005


@pytest.mark.parametrize("body", [{}, {"mass": 200.0}, {"y_centre": 1.3}, {"mass": 100.0, "y_centre": 0.9}])
def test_the_reference_waterline_holds_the_water_the_case_builds(body):
    """postproc's exact equilibrium is taken at the level the water settles
    to, from the fluid particles of the run (n dx^2) and the area the
    floating body displaces (M/rho0).  With the body's outline on the
    lattice (here) the water is also the block less the outline's part in
    it, and the level (water_width water_depth - that part + M/rho0) / W.
    A body that does not start at its draft (heavier, or dropped from above
    the water) moves the level; the reference once took water_depth for it,
    a CG-height error of 0.012 L for mass 200."""
    import tomllib

    from floating_body import settled_waterline  # postproc/floating_body.py
    from psph import cases
    from psph.config_text import to_toml

    cfg = case_config("floating_body", numerics={"dx": 0.05}, body=body)
    kind = cases.get("floating_body").build(cfg).particles.kind
    level = settled_waterline(tomllib.loads(to_toml(cfg)), int(np.count_nonzero(kind == 0)))
    b, t = cfg.body, cfg.tank
    inside = b.width * min(max(t.water_depth - (b.y_centre - b.height / 2), 0.0), b.height)
    geometric = (t.water_width * t.water_depth - inside + b.mass / cfg.fluid.rho0) / t.width
    assert level == pytest.approx(geometric, rel=1e-12)
    if not body:  # the seed's case starts at its floating draft
        assert level == pytest.approx(t.water_depth, abs=1e-15)


def test_a_body_of_a_fraction_of_spacings_is_refused():
    """A body 0.875 m wide at dx = 0.05 (17.5 spacings) had 18 particles
    reaching past its outline, which the exact equilibrium takes; 2 cm from
    the right wall its last particle sat within dx/2 of it, and the guard
    stopped the run at step 1.  Whole spacings fill the outline exactly,
    dx/2 inside it; 0.85 m (17 spacings) runs."""
    from psph import cases
    from psph.errors import ConfigError

    near = case_config("floating_body", numerics={"dx": 0.05},
                       body={"width": 0.875, "x_centre": 2.5425, "cg_offset": 0.0})
    with pytest.raises(ConfigError, match=r"body\.width = 0\.875 is 17\.5000 spacings of numerics\.dx = 0\.05"):
        cases.get("floating_body").build(near)
    whole = case_config("floating_body", numerics={"dx": 0.05},
                        body={"width": 0.85, "x_centre": 2.555, "cg_offset": 0.0})
    built = cases.get("floating_body").build(whole).particles
    body = built.x[built.kind == 2]
    assert body.min() == pytest.approx(2.155) and body.max() == pytest.approx(2.955)  # dx/2 inside 2.13-2.98
