"""Restart from the end of a run whose end time is off the frame grid (the
twin of test_restart.py's end time on the grid up to round-off).  The end
checkpoint comes before the end-of-run frame and record, which are off the
schedule (runner.TimeLoop.finish): a longer run continued from it keeps
the frame grid and drops them.  Launches psph itself."""
import h5py
import numpy as np

from conftest import run_psph
from psph.config import OutputConfig
from psph.io.checkpoint import list_checkpoints
from result_files import assert_well_ordered

INTERVAL = 0.004
GRID = ["--set", f"output.interval={INTERVAL}"]
EVERY = OutputConfig().diagnostics_every  # steps between diagnostics records (the default)


def psph_ok(args):
    res = run_psph([*args, "--quiet"], timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]


def frames(path):
    """([(time, step)] of the frames, their datasets by frame, the steps of
    the diagnostics records)."""
    with h5py.File(path, "r") as f:
        keys = sorted(f["frames"])
        marks = [(f["frames"][k].attrs["time"], int(f["frames"][k].attrs["step"])) for k in keys]
        data = [{name: f["frames"][k][name][()] for name in f["frames"][k]} for k in keys]
        steps = f["diagnostics/step"][()].tolist()
    return marks, data, steps


def test_an_end_time_off_the_frame_grid_is_an_extra_frame_a_restart_drops(tmp_path):
    """A run to 0.01 s with frames every 0.004 s ends with a frame at
    0.01, off the grid.  Continued to 0.02 from its end checkpoint, its
    frames are those of the run straight to 0.02: the times k x 0.004 s
    (the next frame after the checkpoint is 0.012, not one interval after
    the 0.01 frame), those before the checkpoint the same bit for bit
    (the same steps; the later ones differ in the last bits, the stop at
    0.01 having cut a step short); the 0.01 frame and the off-schedule
    end-of-run record are gone, the records every diagnostics_every
    steps and one at the end."""
    psph_ok(["hydrostatic", "--end-time", "0.02", *GRID, "--out", str(tmp_path / "ref")])
    first = tmp_path / "first"
    psph_ok(["hydrostatic", "--end-time", "0.01", *GRID, "--set", "output.checkpoint_every=100000",
             "--out", str(first)])
    marks, _, _ = frames(first / "result.h5")
    assert [t for t, _ in marks] == [0.0, INTERVAL, 2 * INTERVAL, 0.01]
    checkpoint = list_checkpoints(first / "checkpoints")[-1]
    with h5py.File(checkpoint, "r") as f:
        end_step = int(f.attrs["step"])
    assert end_step == marks[-1][1]  # the end checkpoint: the state of the 0.01 frame
    psph_ok(["--restart", str(checkpoint), "--end-time", "0.02"])

    ref_marks, ref_data, _ = frames(tmp_path / "ref" / "result.h5")
    got_marks, got_data, got_steps = frames(first / "result.h5")
    assert_well_ordered(first / "result.h5")
    assert [t for t, _ in got_marks] == [t for t, _ in ref_marks] == [k * INTERVAL for k in range(6)]
    kept = [k for k, (_, step) in enumerate(ref_marks) if step <= end_step]
    assert kept == [0, 1, 2]
    for k in kept:
        assert got_marks[k] == ref_marks[k]
        for name in ref_data[k]:
            assert np.array_equal(got_data[k][name], ref_data[k][name]), (k, name)
    last = got_marks[-1][1]
    assert got_steps == list(range(0, last + 1, EVERY)) + ([last] if last % EVERY else [])
    assert end_step % EVERY != 0 and end_step not in got_steps  # the end record was off the schedule
