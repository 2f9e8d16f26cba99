"""Checkpoint and restart: a run interrupted at step N/2 and continued from
its checkpoint, on the same or another rank count, equals the uninterrupted
run bit for bit (every frame, the diagnostics and the body history).
Launches psph (and mpirun) itself."""
import re
import shutil
import tomllib

import h5py
import numpy as np
import pytest

from conftest import ROOT, run_psph
from psph.io.checkpoint import list_checkpoints
from result_files import assert_same_results

STEPS = 240
HALF = STEPS // 2
CASES = {"dam_break": ["--set", "output.interval=0.004"],
         "floating_body": ["--set", "output.interval=0.02"]}


def psph_ok(args, ranks=0):
    res = run_psph([*args, "--quiet"], ranks=ranks, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    return res


@pytest.fixture(scope="module", params=sorted(CASES))
def uninterrupted(request, tmp_path_factory):
    """(case, base folder, result of the run of STEPS steps without checkpoints)."""
    case = request.param
    base = tmp_path_factory.mktemp(case)
    psph_ok([case, "--max-steps", str(STEPS), *CASES[case], "--out", str(base / "ref")])
    return case, base, base / "ref" / "result.h5"


# (1, 3): the restart's redistribution sends rank 0's particles past rank 1
# to rank 2 (domain.adopt's far moves), which 2 ranks never need
@pytest.mark.parametrize("ranks_before, ranks_after", [(1, 2), (2, 1), (1, 3)])
def test_restart_equals_the_uninterrupted_run(uninterrupted, ranks_before, ranks_after):
    case, base, reference = uninterrupted
    first = base / f"first_{ranks_before}_{ranks_after}"
    # stop at N/2 (max_steps), then continue to N from the checkpoint written at the stop
    psph_ok([case, "--max-steps", str(HALF), *CASES[case], "--out", str(first),
             "--set", f"output.checkpoint_every={HALF // 2}"], ranks=ranks_before)
    checkpoint = first / "checkpoints" / f"step_{HALF:08d}.h5"
    assert checkpoint.is_file()
    with h5py.File(checkpoint, "r") as f:
        assert f.attrs["n_ranks"] == ranks_before and f.attrs["step"] == HALF
    psph_ok(["--restart", str(checkpoint), "--max-steps", str(STEPS)], ranks=ranks_after)
    assert_same_results(reference, first / "result.h5")
    with h5py.File(first / "result.h5", "r") as f:  # the root attributes tell the latest segment
        assert tomllib.loads(f.attrs["config"])["run"]["max_steps"] == STEPS
        assert f.attrs["n_ranks"] == ranks_after
        assert f.attrs["segments"].tolist() == [[0, ranks_before], [HALF, ranks_after]]
    if case == "floating_body":
        with h5py.File(reference, "r") as f:
            assert f["body/theta"].shape[0] > 2 and f["body/theta"][-1] != 0.0


def test_restart_into_another_folder_copies_the_result_file(uninterrupted, tmp_path):
    case, base, reference = uninterrupted
    first = tmp_path / "first"
    psph_ok([case, "--max-steps", str(STEPS), *CASES[case], "--out", str(first),
             "--set", f"output.checkpoint_every={HALF}"])
    assert assert_same_results(reference, first / "result.h5")  # checkpoints change nothing
    psph_ok(["--restart", str(first / "checkpoints" / f"step_{HALF:08d}.h5"),
             "--out", str(tmp_path / "second")], ranks=2)
    assert_same_results(reference, tmp_path / "second" / "result.h5")


def test_only_the_newest_checkpoints_are_kept(tmp_path):
    out = tmp_path / "keep"
    psph_ok(["hydrostatic", "--max-steps", "50", "--out", str(out),
             "--set", "output.checkpoint_every=10", "--set", "output.checkpoint_keep=2"])
    names = [p.name for p in list_checkpoints(out / "checkpoints")]
    assert names == ["step_00000040.h5", "step_00000050.h5"]
    assert not list((out / "checkpoints").glob("*.tmp"))


def test_by_default_the_documented_number_of_checkpoints_is_kept(tmp_path):
    """Without output.checkpoint_keep, the newest checkpoint_keep (N) of the
    README's [output] table are kept: N is read from the README, not from the
    code, so that the documented default is the one checked."""
    keep = int(re.search(r"`checkpoint_keep` \((\d+)\)", (ROOT / "README.md").read_text()).group(1))
    out = tmp_path / "keep"
    psph_ok(["hydrostatic", "--max-steps", "50", "--out", str(out), "--set", "output.checkpoint_every=10"])
    assert 1 <= keep < 5  # fewer than the 5 written (steps 10, 20, ..., 50): pruning shows
    names = [p.name for p in list_checkpoints(out / "checkpoints")]
    assert names == [f"step_{s:08d}.h5" for s in range(50 - 10 * (keep - 1), 51, 10)], names


def test_pruning_removes_the_temporary_file_of_a_killed_write(tmp_path):
    """A checkpoint is written as step_N.h5.tmp and renamed when complete: a
    kill in between leaves the .tmp, which the next pruning removes."""
    from psph.io.checkpoint import prune_checkpoints

    for step in (10, 20, 30):
        (tmp_path / f"step_{step:08d}.h5").write_bytes(b"")
    (tmp_path / "step_00000040.h5.tmp").write_bytes(b"")
    (tmp_path / "notes.txt").write_text("not a checkpoint\n")
    prune_checkpoints(tmp_path, 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "step_00000020.h5", "step_00000030.h5"]


def restart_error(args, tmp_path):
    out = tmp_path / "base"
    if not (out / "checkpoints").exists():
        psph_ok(["hydrostatic", "--max-steps", "10", "--out", str(out),
                 "--set", "output.checkpoint_every=10"])
    ckpt = out / "checkpoints" / "step_00000010.h5"
    return run_psph([a.replace("CKPT", str(ckpt)) for a in args], timeout=120)


@pytest.mark.parametrize("args, message", [
    (["hydrostatic", "--restart", "CKPT"], "either a case or --restart"),
    (["--restart", "CKPT", "--dx", "0.01"], "--dx cannot change on restart"),
    (["--restart", "CKPT", "--set", "numerics.cfl=0.1"], "numerics.cfl cannot change on restart"),
    (["--restart", "CKPT", "--set", "run.end_time=-1"], "run.end_time = -1"),
    # the output schedule is the checkpointed run's: frames and records must go on as they were
    (["--restart", "CKPT", "--set", "output.interval=0.002", "--max-steps", "20"],
     "output.interval cannot change on restart"),
    (["--restart", "CKPT", "--set", "output.diagnostics_every=2", "--max-steps", "20"],
     "output.diagnostics_every cannot change on restart"),
    (["--restart", "nowhere/step_00000010.h5"], "cannot read checkpoint"),
])
def test_bad_restart_is_one_clean_error(tmp_path, args, message):
    res = restart_error(args, tmp_path)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count(message) == 1 and "Traceback" not in res.stderr, res.stderr


def test_a_restart_may_change_checkpointing_and_the_decomposition(tmp_path):
    """output.checkpoint_keep and [parallel] are among what a restart may
    change (README): the restart runs, and the result file's config is the
    restart's, with the new values."""
    res = restart_error(["--restart", "CKPT", "--max-steps", "20", "--quiet",
                         "--set", "output.checkpoint_keep=5", "--set", "parallel.boundary_weight=0.5"],
                        tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    with h5py.File(tmp_path / "base" / "result.h5", "r") as f:
        cfg = tomllib.loads(f.attrs["config"])
        assert f["diagnostics/step"][-1] == 20
    assert cfg["output"]["checkpoint_keep"] == 5 and cfg["parallel"]["boundary_weight"] == 0.5


@pytest.mark.parametrize("damage, message", [
    ("text", "file signature not found"),
    ("empty", "file signature not found"),
    ("result file", "is not a psph checkpoint"),
    ("truncated", "truncated file"),
    ("folder", "cannot read checkpoint"),
])
def test_damaged_checkpoint_is_one_clean_error(tmp_path, damage, message):
    restart_error([], tmp_path)
    ckpt = tmp_path / "base" / "checkpoints" / "step_00000010.h5"
    bad = tmp_path / "bad.h5"
    if damage == "text":
        bad.write_text("not HDF5\n")
    elif damage == "empty":
        bad.write_bytes(b"")
    elif damage == "result file":
        bad = tmp_path / "base" / "result.h5"
    elif damage == "truncated":
        bad.write_bytes(ckpt.read_bytes()[: ckpt.stat().st_size // 2])
    else:
        bad = tmp_path
    res = run_psph(["--restart", str(bad), "--out", str(tmp_path / "x")], timeout=120)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


def _shorten_rho(f):
    rho = f["particles/rho"][:50]
    del f["particles/rho"]
    f["particles/rho"] = rho


def _drop_series_lengths(f):
    for key in [k for k in f.attrs if k.startswith("series:")]:
        del f.attrs[key]


def _replace_bodies(f, value):
    del f["bodies"]
    if value is None:
        f.create_group("bodies")
    else:
        f["bodies"] = value


@pytest.mark.parametrize("edit, message", [
    (_shorten_rho, "/particles/rho has shape (50,), expected"),
    (lambda f: f["particles"].__delitem__("x"), "with fields"),
    (lambda f: f.__delitem__("bodies"), "incomplete"),
    (lambda f: f.attrs.__setitem__("step", "abc"), "attribute has the wrong type"),
    (lambda f: f.attrs.__setitem__("n_total", 7), ", expected (7,)"),
    (lambda f: f.attrs.__delitem__("run_id"), "lacks run_id"),
    (lambda f: f.attrs.__setitem__("failed_step", 11), "is a blow-up dump"),
    (lambda f: _replace_bodies(f, None), "/bodies a dataset"),
    (lambda f: _replace_bodies(f, np.zeros((1, 9))), "holds 1 bodies; its case has 0"),
    (lambda f: _replace_bodies(f, np.zeros((0, 8))), "/bodies has shape (0, 8), expected (n_bodies, 9)"),
    (_drop_series_lengths, "does not give the length of /diagnostics/"),  # once cut every record
])
def test_checkpoint_with_damaged_contents_is_one_clean_error(tmp_path, edit, message):
    """Damage inside a readable file (a short field, a missing dataset or
    attribute) is bad input, named, before any kernel sees the particles."""
    restart_error([], tmp_path)
    bad = tmp_path / "base" / "checkpoints" / "step_00000010.h5"
    with h5py.File(bad, "r+") as f:
        edit(f)
    result = tmp_path / "base" / "result.h5"
    before = result.read_bytes()
    res = run_psph(["--restart", str(bad), "--max-steps", "20"], timeout=120)
    assert res.returncode == 2 and message in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert result.read_bytes() == before


def test_restart_never_touches_another_runs_result_file(tmp_path):
    """Refused, the file untouched.  The refusal once also advised continuing
    from that folder's checkpoints in place: it offers that only for this
    run's own output, not beside another run's result file, with or
    without checkpoints of this run there (here a copy of one)."""
    restart_error([], tmp_path)
    other = tmp_path / "other"
    psph_ok(["hydrostatic", "--max-steps", "5", "--out", str(other)])
    before = (other / "result.h5").read_bytes()
    for with_checkpoint in (False, True):
        if with_checkpoint:
            (other / "checkpoints").mkdir()
            shutil.copy(tmp_path / "base" / "checkpoints" / "step_00000010.h5", other / "checkpoints")
        res = restart_error(["--restart", "CKPT", "--max-steps", "20", "--out", str(other)], tmp_path)
        assert res.returncode == 2 and "its result file holds another run" in res.stderr, res.stderr
        assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
        assert res.stderr.strip().endswith("choose an empty --out folder") and "in place" not in res.stderr
        assert (other / "result.h5").read_bytes() == before


def test_restart_never_discards_output_that_later_checkpoints_continue(tmp_path):
    """Continuing in place from step 10 would cut the result file back to
    step 10 although the checkpoint of step 20 continues it: refused, the
    folder untouched; into another folder it is a branch and runs."""
    out = tmp_path / "run"
    psph_ok(["hydrostatic", "--max-steps", "20", "--out", str(out),
             "--set", "output.checkpoint_every=10", "--set", "output.interval=0.002"])
    before = {p.name: p.read_bytes() for p in (out / "result.h5", *list_checkpoints(out / "checkpoints"))}
    older = out / "checkpoints" / "step_00000010.h5"
    res = run_psph(["--restart", str(older), "--max-steps", "30"], timeout=120)
    assert res.returncode == 2 and "holds later checkpoints (up to step_00000020.h5)" in res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr, res.stderr
    assert {p.name: p.read_bytes() for p in (out / "result.h5", *list_checkpoints(out / "checkpoints"))} == before
    psph_ok(["--restart", str(older), "--max-steps", "30", "--out", str(tmp_path / "branch")])
    with h5py.File(tmp_path / "branch" / "result.h5", "r") as f:
        assert f["diagnostics/step"][-1] == 30 and f.attrs["segments"].tolist() == [[0, 1], [10, 1]]
    assert (out / "result.h5").read_bytes() == before["result.h5"]


def test_a_checkpoint_before_a_restarts_first_record_keeps_the_earlier_records(tmp_path):
    """A restarted run checkpoints before it records anything: that
    checkpoint must still hold the result file's series lengths, or a
    restart from it cuts away every record of the earlier segments (it
    did: /diagnostics/step came out [10, 12] instead of [0, 10, 12])."""
    psph_ok(["hydrostatic", "--max-steps", "12", "--out", str(tmp_path / "ref")])
    out = tmp_path / "chain"
    psph_ok(["hydrostatic", "--max-steps", "3", "--set", "output.checkpoint_every=2", "--out", str(out)])
    psph_ok(["--restart", str(out / "checkpoints" / "step_00000003.h5"), "--max-steps", "6"])
    with h5py.File(out / "result.h5", "r") as f:  # the case in point: the second segment's only
        assert f["diagnostics/step"][()].tolist() == [0, 6]  # record is its last, after the checkpoints
    psph_ok(["--restart", str(out / "checkpoints" / "step_00000006.h5"), "--max-steps", "12"])
    assert_same_results(tmp_path / "ref" / "result.h5", out / "result.h5")


def test_a_refused_restart_leaves_the_result_files_as_they_were(tmp_path):
    """Every check comes before any change: a result file with fewer
    records than the checkpoint expects keeps its frames (the frames after
    the checkpoint's were once deleted before the records were checked), and
    a refused restart into another folder takes back its copy."""
    restart_error([], tmp_path)
    result = tmp_path / "base" / "result.h5"
    with h5py.File(result, "r+") as f:
        assert len(f["frames"]) == 2  # frame 0 and the end frame, which the checkpoint does not hold
        f["diagnostics/dt"].resize(0, axis=0)
    before = result.read_bytes()
    sidecar = result.with_suffix(".xmf").read_bytes()  # a restart that runs removes it until its end
    for out in ([], ["--out", str(tmp_path / "elsewhere")]):
        res = restart_error(["--restart", "CKPT", "--max-steps", "20", *out], tmp_path)
        assert res.returncode == 2 and "/diagnostics/dt records" in res.stderr, res.stderr
        assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
        assert result.read_bytes() == before and result.with_suffix(".xmf").read_bytes() == sidecar
    assert not (tmp_path / "elsewhere" / "result.h5").exists()


def test_a_restart_into_a_folder_with_a_result_file_is_refused(tmp_path):
    """--out holding a branch of the same run (continued from an earlier
    checkpoint): cutting it back to a later checkpoint's counts once mixed
    the branch's end frame and record into the continued run."""
    out = tmp_path / "run"
    psph_ok(["hydrostatic", "--max-steps", "20", "--out", str(out),
             "--set", "output.checkpoint_every=10", "--set", "output.interval=0.002"])
    branch = tmp_path / "branch"
    psph_ok(["--restart", str(out / "checkpoints" / "step_00000010.h5"), "--max-steps", "15",
             "--out", str(branch)])
    before = (branch / "result.h5").read_bytes()
    res = run_psph(["--restart", str(out / "checkpoints" / "step_00000020.h5"), "--max-steps", "30",
                    "--out", str(branch)], timeout=120)
    assert res.returncode == 2, res.stderr
    assert "holds output of this run continued from another checkpoint" in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert (branch / "result.h5").read_bytes() == before
    # the branch's own checkpoints are offered for continuing it in place, and only if it has some
    assert f"or continue from {branch / 'checkpoints'} in place" in res.stderr
    shutil.rmtree(branch / "checkpoints")
    res = run_psph(["--restart", str(out / "checkpoints" / "step_00000020.h5"), "--max-steps", "30",
                    "--out", str(branch)], timeout=120)
    assert res.returncode == 2 and "in place" not in res.stderr, res.stderr
    assert res.stderr.strip().endswith("choose an empty --out folder")


def test_an_end_time_on_the_frame_grid_up_to_round_off_continues_exactly(tmp_path):
    """end_time 0.009 is three frame intervals of 0.003 only up to round-off:
    the run must end on the frame time, so that continuing it to 0.018
    equals the run to 0.018 (it once ended on 0.009, wrote its last frame
    off the schedule, and the restart took a 1e-18 s step first)."""
    assert 3 * 0.003 != 0.009  # the premise: the frame time and the end time differ in the last bit
    grid = ["--set", "output.interval=0.003"]
    psph_ok(["hydrostatic", "--end-time", "0.018", *grid, "--out", str(tmp_path / "ref")])
    first = tmp_path / "first"
    psph_ok(["hydrostatic", "--end-time", "0.009", *grid, "--set", "output.checkpoint_every=100000",
             "--out", str(first)])
    psph_ok(["--restart", str(list_checkpoints(first / "checkpoints")[-1]), "--end-time", "0.018"])
    assert_same_results(tmp_path / "ref" / "result.h5", first / "result.h5")


def test_restart_never_prunes_another_runs_checkpoints(tmp_path):
    """--out into a folder with another run's checkpoints (and no result
    file): the restart's pruning would delete them; refused."""
    restart_error([], tmp_path)
    other = tmp_path / "other"
    psph_ok(["hydrostatic", "--max-steps", "5", "--out", str(other),
             "--set", "output.checkpoint_every=5"])
    (other / "result.h5").unlink()
    res = restart_error(["--restart", "CKPT", "--max-steps", "20", "--out", str(other)], tmp_path)
    assert res.returncode == 2 and "holds checkpoints of another run (step_00000005.h5)" in res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr, res.stderr
    assert [c.name for c in list_checkpoints(other / "checkpoints")] == ["step_00000005.h5"]


@pytest.mark.parametrize("args, message", [
    (["--max-steps", "10"], "run.max_steps = 10 is not beyond the checkpoint's step 10"),
    (["--max-steps", "4"], "run.max_steps = 4 is not beyond"),
    (["--end-time", "1e-9", "--max-steps", "0"], "run.end_time = 1e-09 s is not beyond the checkpoint's time"),
])
def test_restart_that_would_run_nothing_is_bad_input(tmp_path, args, message):
    res = restart_error(["--restart", "CKPT", *args], tmp_path)
    assert res.returncode == 2 and message in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


def test_restart_from_a_run_that_reached_its_end_time_is_bad_input(tmp_path):
    """A run ended by run.end_time (its last step lands on it, up to the
    round-off RunConfig.time_tolerance allows) has nothing left to run at
    that end time: its end checkpoint with the same end time is refused."""
    out = tmp_path / "ended"
    psph_ok(["hydrostatic", "--end-time", "0.01", "--out", str(out),
             "--set", "output.checkpoint_every=100000"])
    end = list_checkpoints(out / "checkpoints")[-1]
    with h5py.File(end, "r") as f:
        assert abs(f.attrs["time"] - 0.01) <= 1e-12  # the premise: it ended at the end time
    res = run_psph(["--restart", str(end)], timeout=120)
    assert res.returncode == 2, res.stderr
    assert "run.end_time = 0.01 s is not beyond the checkpoint's time" in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


@pytest.mark.parametrize("out", [[], ["--out", "branch"]])
def test_a_checkpoint_outside_a_checkpoints_folder_is_refused_and_nothing_written(tmp_path, out):
    """A checkpoint copied out of DIR/checkpoints/ has no result file beside
    it to continue: refused by name before any folder is touched (the error
    once named a result file in the folder above the copy, and left a lock
    file there)."""
    restart_error([], tmp_path)
    copies = tmp_path / "copies"
    copies.mkdir()
    ckpt = shutil.copy(tmp_path / "base" / "checkpoints" / "step_00000010.h5", copies)
    res = run_psph(["--restart", str(ckpt), "--max-steps", "20",
                    *[str(tmp_path / a) if a == "branch" else a for a in out]], timeout=120)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert f"--restart {ckpt}: not in a checkpoints/ folder (it is in {copies})" in res.stderr, res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["base", "copies"]
    assert [p.name for p in copies.iterdir()] == ["step_00000010.h5"]


def test_restart_without_its_result_file_is_bad_input(tmp_path):
    restart_error([], tmp_path)
    alone = tmp_path / "alone" / "checkpoints"
    alone.mkdir(parents=True)
    ckpt = shutil.copy(tmp_path / "base" / "checkpoints" / "step_00000010.h5", alone)
    res = run_psph(["--restart", str(ckpt), "--max-steps", "20"], timeout=120)
    assert res.returncode == 2 and "alone/result.h5 (beside the checkpoints/ folder) does not exist" in res.stderr, res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


def test_wall_clock_checkpoints(tmp_path):
    """output.checkpoint_seconds: checkpoints by wall time, agreed over the
    ranks (2 here), and the newest one continues to the same end."""
    out = tmp_path / "wall"
    # the interval from this machine's own pace: a first run's loop time / 12
    # gives about 12 checkpoints (at least 3 even if the pace varies 4x)
    first = run_psph(["hydrostatic", "--max-steps", "1500", "--out", str(tmp_path / "pace")],
                     ranks=2, timeout=600)
    assert first.returncode == 0, first.stderr[-3000:]
    loop_seconds = float(re.search(r"particles, ([0-9.]+) s wall", first.stdout).group(1))
    interval = float(f"{loop_seconds / 12:.4g}")
    psph_ok(["hydrostatic", "--max-steps", "1500", "--out", str(out),
             "--set", f"output.checkpoint_seconds={interval}",
             "--set", "output.checkpoint_keep=100"], ranks=2)
    steps = [int(p.stem.split("_")[1]) for p in list_checkpoints(out / "checkpoints")]
    assert len(steps) >= 3 and steps[-1] == 1500, steps  # several during the run, one at the end
    # and no more than one per interval of this run's own wall time (+ the end's):
    # a clock not reset at each checkpoint made one every step after the first
    with h5py.File(out / "result.h5", "r") as f:
        wall = float(f["diagnostics"]["wall_time"][-1])
    assert len(steps) <= wall / interval + 2, (steps, wall, interval)
    middle = out / "checkpoints" / f"step_{steps[len(steps) // 2]:08d}.h5"
    again = tmp_path / "again"
    psph_ok(["--restart", str(middle), "--out", str(again)])
    assert_same_results(out / "result.h5", again / "result.h5")


def test_a_fresh_run_refuses_a_folder_with_another_runs_checkpoints(tmp_path):
    """Otherwise it would replace the result file those checkpoints continue,
    and prune its own checkpoints as older than them."""
    out = tmp_path / "earlier"
    psph_ok(["hydrostatic", "--max-steps", "30", "--out", str(out),
             "--set", "output.checkpoint_every=10"])
    files = sorted(out.rglob("*.h5"))
    before = {p: p.read_bytes() for p in files}
    res = run_psph(["hydrostatic", "--max-steps", "15", "--out", str(out), "--quiet",
                    "--set", "output.checkpoint_every=5"], ranks=2)
    assert res.returncode == 2, res.stderr[-3000:]
    assert res.stderr.count("psph: error: ") == 1 and "Traceback" not in res.stderr, res.stderr
    assert f"continue that run with --restart {out / 'checkpoints' / 'step_00000030.h5'}" in res.stderr
    assert sorted(out.rglob("*.h5")) == files
    assert all(p.read_bytes() == before[p] for p in files)
    psph_ok(["--restart", str(out / "checkpoints" / "step_00000030.h5"), "--max-steps", "40"])
