"""The blow-up guard: each cause, injected on rank 1 only, stops both ranks
(no hang: the subprocess timeout) with exit code 3 and the cause, step, gid and position named
once; the last good state is written and equals the uninjected run's state
at that step."""
import subprocess
import sys

import h5py
import numpy as np
import pytest

from conftest import ROOT, mpi_env, run_job, run_psph, stderr_of
from psph.config import FluidConfig, GuardConfig
from psph.physics.guard import (BODY_AT_WALL, DENSITY_HIGH, DENSITY_LOW, NOT_FINITE, OUTSIDE_BOX,
                                SOUND, first_unphysical)

STEP = 20
CAUSES = {"nan": "a non-finite (NaN or inf) field",
          "density": "the fluid density rose above the guard band",
          "low": "the fluid density fell below the guard band",
          "outside": "a particle left the domain box",
          "dt": "the time step collapsed"}


# A guard that stopped only rank 1 would leave rank 0 waiting in the next
# collective for ever: the timeout is what detects that hang (the run's
# duration is not asserted; timing belongs to the benchmarks).  A run takes
# ~3 s with numba's cache warm and ~15 s cold (the warm-up compiles every
# kernel); 120 s leaves room for a loaded, shared machine and still ends a
# hang.
NO_HANG_TIMEOUT = 120


def inject(cause, out, case=("dam_break",)):
    cmd = ["mpirun", "-n", "2", "--oversubscribe", sys.executable,
           str(ROOT / "tests" / "inject_blowup.py"), cause, str(STEP),
           *case, "--max-steps", "60", "--out", str(out), "--quiet"]
    try:
        return run_job(cmd, NO_HANG_TIMEOUT, env=mpi_env(), cwd=str(ROOT))
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"{cause}: the job hung, still running after {exc.timeout} s\n{stderr_of(exc)}")


@pytest.mark.parametrize("cause", sorted(CAUSES))
def test_injected_blowup_stops_both_ranks(tmp_path, cause):
    res = inject(cause, tmp_path / cause)
    assert res.returncode == 3, res.stderr[-3000:]
    assert res.stderr.count(CAUSES[cause]) == 1, res.stderr
    assert res.stderr.count(f"blow-up in step {STEP}:") == 1, res.stderr
    assert "particle gid" in res.stderr and "x = " in res.stderr
    if cause in ("density", "low"):  # the band in kg/m3: the guard's fractions of rho0
        g, rho0 = GuardConfig(), FluidConfig().rho0
        assert f"(guard band {g.density_min * rho0:.6g} to {g.density_max * rho0:.6g})" in res.stderr
    if cause == "dt":  # the injected particle is the one that set the step
        assert "fastest: particle gid" in res.stderr and "|v| = 1.000e+05 m/s" in res.stderr
    assert "Traceback" not in res.stderr
    with h5py.File(tmp_path / cause / "result.h5", "r") as f:  # closed cleanly
        assert "000000" in f["frames"]


@pytest.mark.parametrize("case", [("dam_break",), ("floating_body", "--dx", "0.05")])
def test_last_good_state_is_the_state_before_the_failing_step(tmp_path, case):
    """The dump equals the uninjected run's checkpoint at that step: the
    particles and, for a floating body, the body's state (which once came
    from the failing step: the last good state kept the bodies uncopied)."""
    res = inject("nan", tmp_path / "bad", case)
    assert res.returncode == 3
    ok = run_psph([*case, "--max-steps", str(STEP - 1), "--out", str(tmp_path / "good"),
                   "--set", f"output.checkpoint_every={STEP - 1}", "--quiet"])
    assert ok.returncode == 0, ok.stderr
    with h5py.File(tmp_path / "bad" / "blowup.h5", "r") as dump, \
            h5py.File(tmp_path / "good" / "checkpoints" / f"step_{STEP - 1:08d}.h5", "r") as good:
        assert dump.attrs["step"] == good.attrs["step"] == STEP - 1
        assert dump.attrs["failed_step"] == STEP
        assert dump.attrs["time"] == good.attrs["time"] and dump.attrs["dt"] == good.attrs["dt"]
        for name in good["particles"]:
            assert np.array_equal(dump["particles"][name][()], good["particles"][name][()]), name
        assert ("bodies" in good) == ("bodies" in dump)
        if case[0] == "floating_body":
            assert good["bodies"].shape[0] == 1
        if "bodies" in good:
            assert np.array_equal(dump["bodies"][()], good["bodies"][()])
    if case[0] != "dam_break":
        return
    with h5py.File(tmp_path / "good" / "result.h5", "r") as res, \
            h5py.File(tmp_path / "bad" / "blowup.h5", "r") as dump:
        last = res["frames"][sorted(res["frames"])[-1]]  # the good run's final frame, same step
        assert last.attrs["step"] == STEP - 1
        fluid = last["kind"][()] == 0  # the dump's fluid p is that of its rho, as in a frame
        assert np.array_equal(dump["particles"]["p"][()][fluid], last["p"][()][fluid])

    # a fresh run in the same folder removes the stale dump (it would pass for its own)
    again = run_psph(["dam_break", "--max-steps", "5", "--out", str(tmp_path / "bad"), "--quiet"])
    assert again.returncode == 0, again.stderr
    assert again.stderr.count("blow-up dump of an earlier run") == 1, again.stderr
    assert not (tmp_path / "bad" / "blowup.h5").exists()


def test_a_body_whose_state_overflows_is_a_blowup_on_both_ranks(tmp_path):
    """An inertia of 1e-308 kg m turns the first step's torque (~100 N)
    into an infinite angular acceleration: a blow-up naming the body (exit
    3, one line), not an exception from the rotation's cos(inf)."""
    out = tmp_path / "spin"
    try:
        res = run_psph(["floating_body", "--set", "body.inertia=1e-308", "--max-steps", "5",
                        "--out", str(out), "--quiet"], timeout=NO_HANG_TIMEOUT, ranks=2)
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"the job hung, still running after {exc.timeout} s\n{stderr_of(exc)}")
    assert res.returncode == 3, res.stderr[-3000:]
    assert "Traceback" not in res.stderr
    assert res.stderr.count("blow-up in step 1: body 0: a non-finite state") == 1, res.stderr
    assert "body.inertia = 1e-308" in res.stderr
    with h5py.File(out / "blowup.h5", "r") as dump:
        assert dump.attrs["failed_step"] == 1


def guard(fixed=False, **changes):
    """Particles 0, 1, 3 fluid, 2 a wall's, 4 body 0's (fixed or free); the
    domain box [0, 1)^2, the tank's inner faces x = 0.05, x = 0.95, y = 0.05
    and half a spacing 0.01."""
    n = 5
    f = {k: np.zeros(n) for k in ("x", "y", "vx", "vy", "ax", "ay", "drho")}
    f["x"] = f["y"] = np.linspace(0.1, 0.5, n)
    f["rho"] = np.full(n, 1000.0)
    f["kind"] = np.array([0, 0, 1, 0, 2], np.int8)
    f["body"] = np.array([-1, -1, -1, -1, 0], np.int8)
    for key, (i, value) in changes.items():
        f[key] = f[key].copy()
        f[key][i] = value
    return first_unphysical(f["x"], f["y"], f["vx"], f["vy"], f["rho"], f["ax"], f["ay"],
                            f["drho"], f["kind"], 0.0, 1.0, 0.0, 1.0, 700.0, 1300.0,
                            f["body"], np.array([not fixed]), 0.05, 0.95, 0.05, 0.01)


@pytest.mark.parametrize("changes, expected", [
    ({}, (-1, SOUND)),
    *[({field: (k % 5, value)}, (k % 5, NOT_FINITE))  # every field, of fluid and other kinds
      for k, (field, value) in enumerate([("x", np.nan), ("y", -np.inf), ("vx", np.nan), ("vy", np.inf),
                                          ("rho", np.nan), ("ax", -np.inf), ("ay", np.inf),
                                          ("drho", np.nan)])],
    ({"y": (4, 1.0)}, (4, OUTSIDE_BOX)),        # the box is half-open [0, 1)
    ({"x": (0, -1e-9)}, (0, OUTSIDE_BOX)),
    ({"rho": (3, 699.9)}, (3, DENSITY_LOW)),
    ({"rho": (1, 1300.1)}, (1, DENSITY_HIGH)),
    ({"rho": (2, 5000.0)}, (-1, SOUND)),        # a wall particle's density is not the fluid's
    ({"x": (4, 0.0599)}, (4, BODY_AT_WALL)),    # within half a spacing of the left face
    ({"x": (4, 0.0601)}, (-1, SOUND)),          # clear of it
    ({"x": (4, 0.9401)}, (4, BODY_AT_WALL)),    # the right face
    ({"y": (4, 0.0599)}, (4, BODY_AT_WALL)),    # the bottom
    ({"y": (4, 0.99)}, (-1, SOUND)),            # no lid: above the water is free
    ({"x": (0, 0.0599)}, (-1, SOUND)),          # a fluid particle may lie there
])
def test_guard_kernel_names_the_first_unsound_particle(changes, expected):
    assert tuple(guard(**changes)) == expected


def test_a_fixed_body_may_touch_the_walls():
    """The dam break's gate slides along the bottom: a fixed body moves as prescribed."""
    assert tuple(guard(fixed=True, y=(4, 0.0599))) == (-1, SOUND)


def test_a_floating_body_that_reaches_a_wall_is_a_blowup(tmp_path):
    """Body and wall particles do not interact (only the fluid between them
    does), so a body heeling against the left wall used to pass into it
    until a particle left the domain (t = 1.2 s).  It now stops when its
    surface reaches the wall, exit 3, with the last good state written."""
    res = run_psph(["floating_body", "--dx", "0.05", "--end-time", "1.5", "--set", "body.x_centre=0.45",
                    "--set", "body.cg_offset=-0.15", "--quiet", "--out", str(tmp_path)], timeout=300)
    assert res.returncode == 3, res.stderr[-3000:]
    err = res.stderr
    assert err.count("a floating body reached a tank wall (psph has no body-wall contact): "
                     "particle gid") == 1 and "(body 0) at x = 0.02" in err, err
    with h5py.File(tmp_path / "blowup.h5", "r") as dump:
        assert dump.attrs["time"] < 0.5


def test_a_body_particle_leaving_the_domain_names_its_body(tmp_path):
    """A body far too light for its fluid load (1 g/m against 160 kg/m) is
    flung out of the domain within a few steps (the explicit coupling: the
    time step does not look at the body).  The message names the body, not
    only a particle gid a user would have to look up."""
    res = run_psph(["floating_body", "--dx", "0.1", "--end-time", "0.1", "--set", "body.mass=1e-3",
                    "--quiet", "--out", str(tmp_path)], timeout=300)
    assert res.returncode == 3, res.stderr[-3000:]
    assert res.stderr.count("(of body 0) left the domain at") == 1, res.stderr


def test_a_floating_body_that_reaches_the_right_wall_is_a_blowup(tmp_path):
    """The mirror image of the left wall's case above (the body as far from
    the right wall, its CG shifted to the right): it stops when a body
    particle comes within half a spacing of the right wall's inner face
    x = tank.width, exit 3, with the last good state written."""
    import re

    from physics_runs import case_config

    width, dx = case_config("floating_body").tank.width, 0.05  # the case's tank, the run's spacing
    res = run_psph(["floating_body", "--dx", str(dx), "--end-time", "1.5",
                    "--set", f"body.x_centre={width - 0.45}", "--set", "body.cg_offset=0.15",
                    "--quiet", "--out", str(tmp_path)], timeout=300)
    assert res.returncode == 3, res.stderr[-3000:]
    err = res.stderr
    assert err.count("a floating body reached a tank wall (psph has no body-wall contact): "
                     "particle gid") == 1, err
    x = float(re.search(r"\(body 0\) at x = ([0-9.e+-]+),", err).group(1))
    assert width - 0.5 * dx < x <= width, err
    with h5py.File(tmp_path / "blowup.h5", "r") as dump:
        assert dump.attrs["time"] < 0.5


def test_a_fixed_body_at_a_wall_passes_the_solvers_guard(comm):
    """check_state hands the guard which bodies are free: the dam break's
    gate (a fixed body) slid a quarter spacing into the bed is no blow-up,
    while the same particles of a free body are one, naming the body."""
    import dataclasses

    from physics_runs import case_config
    from psph.errors import BlowUpError
    from psph.physics.fluid import BODY
    from psph.runner import set_up
    from psph.solver import check_state

    cfg = case_config("dam_break", gate={"speed": 1.0}, numerics={"dx": 0.146 / 10})
    setup, dom, prm = set_up(cfg, comm)
    assert [rigid.fixed for rigid in prm.bodies] == [True]
    owned = dom.distribute(setup.particles)
    gate = owned.kind == BODY
    assert gate.any() and owned.y[gate].min() == pytest.approx(0.5 * cfg.numerics.dx)
    owned.y[gate] -= 0.25 * cfg.numerics.dx  # within half a spacing of the bed y = 0
    check_state(dom, owned, prm)
    free = dataclasses.replace(prm, bodies=tuple(dataclasses.replace(r, fixed=False) for r in prm.bodies))
    with pytest.raises(BlowUpError, match=r"a floating body reached a tank wall .*\(body 0\)"):
        check_state(dom, owned, free)


def test_still_water_stays_above_the_largest_dt_floor(tmp_path):
    """guard.dt_min_fraction is a fraction of the acoustic step cfl h/c0;
    its largest allowed value, 0.5, is the floor dt reaches at |v| = c0
    (dt = cfl h/(c0 + |v|), DESIGN section 3).  Still water moves far
    slower than c0, so a short run ends normally with every dt above the
    floor 0.5 cfl h/c0."""
    from physics_runs import case_config
    from psph.io.hdf5 import read_series

    fraction = 0.5
    cfg = case_config("hydrostatic", guard={"dt_min_fraction": fraction})
    res = run_psph(["hydrostatic", "--max-steps", "20", "--set", f"guard.dt_min_fraction={fraction}",
                    "--quiet", "--out", str(tmp_path)], timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    dt = read_series(tmp_path / "result.h5", "diagnostics")["dt"]
    assert dt.size >= 3 and dt.min() >= fraction * cfg.numerics.cfl * cfg.h / cfg.c0
