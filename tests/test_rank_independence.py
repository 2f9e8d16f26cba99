"""The same run on 1, 2 and 3 ranks gives bit-identical result files
(frames, diagnostics) and a valid XDMF sidecar.  Launches mpirun itself."""
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from conftest import run_psph
from result_files import assert_same_results, datasets

STEPS = 300
UNRANKED_ATTRS = {"n_ranks", "segments", "run_id"}  # the rank count is recorded by design; run_id is unique


def run_ranks(base, correction, rank_counts, case="dam_break", interval=0.004, extra=()):
    paths = {}
    for ranks in rank_counts:
        out = base / f"{correction}_r{ranks}"
        res = run_psph([case, "--max-steps", str(STEPS), "--out", str(out), "--quiet",
                        "--set", f"output.interval={interval}",
                        "--set", f"density.correction={correction}", *extra],
                       ranks=ranks, timeout=600)
        assert res.returncode == 0, res.stderr[-3000:]
        paths[ranks] = out / "result.h5"
    return paths


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The default (PAEI) on 1, 2 and 3 ranks."""
    return run_ranks(tmp_path_factory.mktemp("ranks"), "paei", (1, 2, 3))


def assert_identical(path_a, path_b):
    ref = assert_same_results(path_a, path_b)
    assert ref["diagnostics/step"][-1] == STEPS
    attrs_a, attrs_b = (datasets(p)[1] for p in (path_a, path_b))
    for key in attrs_a.keys() - UNRANKED_ATTRS:
        assert attrs_a[key] == attrs_b[key], key
    assert attrs_a.keys() == attrs_b.keys()


@pytest.mark.parametrize("ranks", [2, 3])
def test_bit_identical_to_one_rank(runs, ranks):
    assert_identical(runs[1], runs[ranks])
    with h5py.File(runs[ranks], "r") as f:
        assert f.attrs["n_ranks"] == ranks and f.attrs["segments"].tolist() == [[0, ranks]]


def test_frame_rows_are_in_gid_order(runs):
    """The documented layout (DESIGN section 7): each frame's rows are the
    particles in ascending gid order, gids 0 to N-1, on any rank count.  The
    comparison above cannot see a file written in another order: the strips
    are contiguous, so every rank count would concatenate the same one."""
    for ranks, path in runs.items():
        with h5py.File(path, "r") as f:
            for name, frame in f["frames"].items():
                gid = frame["gid"][()]
                assert np.array_equal(gid, np.arange(gid.size)), (ranks, name)


@pytest.mark.parametrize("correction", ["none", "shepard", "delta"])
def test_every_correction_is_rank_independent(tmp_path_factory, correction):
    paths = run_ranks(tmp_path_factory.mktemp(correction), correction, (1, 2))
    assert_identical(paths[1], paths[2])


def test_paei_linear_fit_is_rank_independent(tmp_path_factory):
    paths = run_ranks(tmp_path_factory.mktemp("paei_linear"), "paei", (1, 2),
                      extra=("--set", "density.paei_fit=linear"))
    assert_identical(paths[1], paths[2])
    with h5py.File(paths[1], "r") as f:  # the fit was the one run
        assert "paei_fit = \"linear\"" in f.attrs["config"]


@pytest.fixture(scope="module")
def body_runs(tmp_path_factory):
    """The floating body (default walls: rigid) on 1 and 2 ranks."""
    return run_ranks(tmp_path_factory.mktemp("body"), "paei", (1, 2), "floating_body", 0.02)


def test_floating_body_is_rank_independent(body_runs):
    """Body history (force, torque, CG, angle) and frames: 1 rank == 2 ranks."""
    paths = body_runs
    assert_identical(paths[1], paths[2])
    ref, _, _ = datasets(paths[1])
    assert "body/torque" in ref and np.any(ref["body/torque"] != 0)


@pytest.mark.parametrize("wall_velocity", ["noslip", "freeslip"])
def test_each_wall_velocity_is_rank_independent(tmp_path_factory, body_runs, wall_velocity):
    """The no-slip velocities of walls and body come from their owners (the
    ghosts' are refreshed), so the floating body is the same on 1 and 2 ranks;
    and the choice does change the run (the body's load differs from rigid's)."""
    extra = ("--set", f"numerics.wall_velocity={wall_velocity}")
    paths = run_ranks(tmp_path_factory.mktemp(wall_velocity), "paei", (1, 2), "floating_body",
                      0.02, extra)
    assert_identical(paths[1], paths[2])
    changed, rigid = (datasets(p[1])[0]["body/force"] for p in (paths, body_runs))
    assert np.any(changed != rigid)


def test_xdmf_sidecar_points_into_the_file(runs):
    xmf = runs[2].with_suffix(".xmf")
    root = ET.parse(xmf).getroot()
    grids = root.findall(".//Grid[@GridType='Uniform']")
    with h5py.File(runs[2], "r") as f:
        assert len(grids) == len(f["frames"])
        for grid in grids:
            n = int(grid.find("Topology").get("NumberOfElements"))
            for item in grid.iter("DataItem"):
                fname, path = item.text.split(":")
                assert fname == runs[2].name
                dset = f[path]
                dims = tuple(int(d) for d in item.get("Dimensions").split())
                assert dset.shape == dims and dims[0] == n
            t = float(grid.find("Time").get("Value"))
            key = grid.get("Name").removeprefix("frame")
            assert f["frames"][key].attrs["time"] == t
            # each field where its name says: the positions as geometry, every
            # other dataset of the frame once, as an attribute of its own name
            base = f"/frames/{key}"
            assert grid.find("Geometry/DataItem").text == f"{runs[2].name}:{base}/x"
            named = {a.get("Name"): a.find("DataItem").text.split(":")[1] for a in grid.iter("Attribute")}
            assert named == {("velocity" if d == "v" else d): f"{base}/{d}" for d in f["frames"][key] if d != "x"}


def test_gated_dam_break_is_rank_independent(tmp_path_factory):
    """The dam break held by a lifted gate (a body the fluid does not move):
    frames and the gate's load history, 1 rank == 2 ranks.  (The cut lies
    in the column, left of the gate; a body cut through by a strip boundary
    is the floating body's test above.)"""
    paths = run_ranks(tmp_path_factory.mktemp("gate"), "paei", (1, 2),
                      extra=("--set", "gate.speed=2.0"))
    assert_identical(paths[1], paths[2])
    ref, _, _ = datasets(paths[1])
    assert "body/force" in ref and np.all(ref["body/force"][:, 0] != 0)


# The body 0.8 m wide at x = 0.4625 in a tank 1.2 m wide, dx = 0.025: its
# start positions x_G + R(0) xi move 16 of its particles from the builder's
# x (round-off below a lattice line) into the column left of it, which on 4
# ranks is the previous strip's.
BODY_AT_A_COLUMN_EDGE = {"numerics": {"dx": 0.025}, "body": {"x_centre": 0.4625},
                         "tank": {"width": 1.2, "water_width": 1.2}}


def test_a_body_placed_into_the_next_column_is_sorted_by_where_it_starts():
    """The first view must use the cells of the particles' start positions.
    The bodies were placed after the distribution had sorted the particles
    and recorded their cells, so the t = 0 force pass used stale cells."""
    from physics_runs import case_config
    from psph.parallel.comm import Comm
    from psph.runner import set_up
    from psph.solver import initialise

    cfg = case_config("floating_body", **BODY_AT_A_COLUMN_EDGE)
    setup, dom, prm = set_up(cfg, Comm())
    built = dom.local_cells(setup.particles.x, setup.particles.y)
    state = initialise(dom, setup.particles, prm, [state for _, state in setup.bodies])
    o = state.owned
    assert np.array_equal(dom.owned_cells(o), dom.local_cells(o.x, o.y))
    moved = built[o.gid] != dom.local_cells(o.x, o.y)  # one rank: owned rows are all gids
    assert moved.sum() == 16 and np.all(o.kind[moved] == 2)  # the case in point


def test_a_body_placed_across_a_cut_is_rank_independent(tmp_path):
    """The same body on 4 ranks, where the column it moves into is another
    strip's: it once differed from 1 rank from t = 0 (found with x
    = 0.42 in a tank 1 m wide at dx = 0.04: at step 10 the body force was
    (-132.912, 1449.471) N/m against (-132.648, 1468.812))."""
    extra = [f"--set={section}.{key}={value}" for section, keys in BODY_AT_A_COLUMN_EDGE.items()
             for key, value in keys.items()]
    paths = run_ranks(tmp_path, "paei", (1, 4), "floating_body", 0.02, extra)
    assert_identical(paths[1], paths[4])
