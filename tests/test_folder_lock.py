"""One run per output folder at a time: a second psph run into a folder that
a running job holds is refused (exit 2, naming the holder) instead of
truncating that job's result file, and a killed run leaves no stale lock."""
import os
import signal
import subprocess
import sys

import h5py
import pytest

from conftest import ROOT, mpi_env, run_psph
from physics_runs import case_config
from psph.errors import ConfigError
from psph.folders import LOCK_NAME, lock_output_folder, prepare_output
from psph.parallel.comm import Comm
from psph.runner import run_case

LONG = ["dam_break", "--max-steps", "3000", "--set", "output.interval=0.01"]


def start(out):
    """A serial run into ``out``, returned once its time loop runs."""
    proc = subprocess.Popen([sys.executable, "-m", "psph", *LONG, "--out", str(out)], cwd=str(ROOT),
                            env=mpi_env(), text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    for line in proc.stdout:
        if line.startswith("step "):
            return proc
    raise AssertionError("the run ended before its first step: " + proc.stderr.read()[-3000:])


def test_the_lock_is_exclusive_and_names_its_holder(tmp_path):
    first = lock_output_folder(tmp_path)
    assert first is not None
    with pytest.raises(ConfigError) as err:
        lock_output_folder(tmp_path)  # another open file, as another process would have
    assert f"is in use by another psph run (pid {os.getpid()} on " in str(err.value)
    first.close()
    again = lock_output_folder(tmp_path)  # free once the holder is gone
    assert again is not None
    again.close()


def test_a_refused_folder_is_left_unlocked(tmp_path):
    """prepare_output takes the lock, then refuses a fresh run into a folder
    with an earlier run's checkpoints: the refusal releases the lock itself.
    The exception is kept (its traceback holds prepare_output's frame, and
    so the lock file, as a caller reporting it does): the folder must be
    free all the same, e.g. for an in-process caller's next try."""
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints" / "step_00000010.h5").write_bytes(b"")
    with pytest.raises(ConfigError, match="checkpoint\\(s\\) of an earlier run") as refused:
        prepare_output(tmp_path, fresh=True)
    again = lock_output_folder(tmp_path)
    assert again is not None and refused.value is not None
    again.close()


def test_a_run_that_fails_leaves_its_folder_unlocked(tmp_path):
    """run_case holds the folder's lock for the run and releases it however
    the run ends, also by an error after the lock was taken (here: a
    restart from a checkpoint that does not exist), while the error, with
    the traceback that holds run_case's frame, is still alive."""
    cfg = case_config("hydrostatic", run={"max_steps": 3})
    with pytest.raises(ConfigError, match="step_00000001.h5 does not exist") as failed:
        run_case(cfg, Comm(), tmp_path, quiet=True, restart=tmp_path / "checkpoints" / "step_00000001.h5")
    assert (tmp_path / LOCK_NAME).exists()  # the control: the lock had been taken
    again = lock_output_folder(tmp_path)
    assert again is not None and failed.value is not None
    again.close()


def test_a_second_run_into_a_running_jobs_folder_is_refused(tmp_path):
    out = tmp_path / "busy"
    proc = start(out)
    try:
        second = run_psph(["hydrostatic", "--max-steps", "5", "--quiet", "--out", str(out)], ranks=2)
        assert second.returncode == 2, second.stderr[-3000:]
        assert second.stderr.count("psph: error: ") == 1 and "Traceback" not in second.stderr
        assert f"is in use by another psph run (pid {proc.pid} on " in second.stderr
    finally:
        _, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr[-3000:]
    with h5py.File(out / "result.h5", "r") as f:  # the first job's output, whole
        assert f.attrs["case"] == "dam_break" and f["diagnostics"]["step"][-1] == 3000


def test_a_killed_run_leaves_no_stale_lock(tmp_path):
    out = tmp_path / "killed"
    proc = start(out)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert (out / LOCK_NAME).exists()  # the file stays; the lock went with the process
    res = run_psph(["hydrostatic", "--max-steps", "5", "--quiet", "--out", str(out)])
    assert res.returncode == 0, res.stderr[-3000:]
