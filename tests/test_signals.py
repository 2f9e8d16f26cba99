"""Kills: a run under mpirun -n 2 stopped by SIGTERM (or SIGUSR1) at a
random moment checkpoints, exits with code 4 and continues to the same
result as an uninterrupted run; a SIGKILL in the middle of writing a
checkpoint leaves the previous one intact and usable."""
import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest

from conftest import ROOT, kill_job, mpi_env, run_job, run_psph
from physics_runs import case_config
from psph.errors import StopRequested
from psph.parallel.comm import Comm
from psph.runner import run_case
from psph.stop import STOP_SIGNALS, StopRequest
from psph.io.checkpoint import list_checkpoints
from result_files import assert_same_results

SEED = 20261214  # the kill moments are random, drawn reproducibly
STEPS = 1500
ARGS = ["dam_break", "--max-steps", str(STEPS), "--set", "output.interval=0.01"]
# the two ways to start psph: the module, and the console script pyproject.toml installs
LAUNCHERS = {"python -m psph": [sys.executable, "-m", "psph"],
             "psph script": [str(Path(sys.executable).parent / "psph")]}


LAUNCHED: list[subprocess.Popen] = []


@pytest.fixture(autouse=True)
def no_job_left_behind():
    """A job a failed test leaves running (a hang) is killed with all its
    ranks (conftest.kill_job), not left to take the cores."""
    yield
    while LAUNCHED:
        proc = LAUNCHED.pop()
        if proc.poll() is None:
            kill_job(proc)
            proc.communicate()


def launch(args, out, env=None, launcher="python -m psph"):
    cmd = ["mpirun", "-n", "2", "--oversubscribe", *LAUNCHERS[launcher], *args,
           "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=str(ROOT), env=env or mpi_env(), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    LAUNCHED.append(proc)
    return proc


def wait_for_first_step(proc):
    """Block until rank 0 prints its first progress line (the time loop runs)."""
    for line in proc.stdout:
        if line.startswith("step "):
            return
    raise AssertionError("the run ended before its first step")


def ranks_of(proc):
    out = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout
    pids = [int(p) for p in out.split()]
    assert len(pids) == 2, pids
    return pids


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run's result and the wall time of its time loop."""
    out = tmp_path_factory.mktemp("sig") / "ref"
    res = run_psph([*ARGS, "--out", str(out)], ranks=2, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    loop_seconds = float(re.search(r"particles, ([0-9.]+) s wall", res.stdout).group(1))
    return out / "result.h5", loop_seconds


def test_sigterm_at_random_moments_then_restart(reference, tmp_path):
    result, loop_seconds = reference
    rng = random.Random(SEED)
    # SIGTERM to the ranks (what a batch system sends to every process of a
    # job), SIGUSR1 to mpirun (forwarded without a kill), SIGTERM to mpirun
    # (forwarded, with a SIGKILL about 1 s later: mpirun itself then exits 1)
    plans = [("ranks", signal.SIGTERM), ("ranks", signal.SIGTERM), ("mpirun", signal.SIGUSR1),
             ("mpirun", signal.SIGTERM)]
    stopped = 0
    for trial, (target, sig) in enumerate(plans):
        out = tmp_path / f"kill{trial}"
        proc = launch([*ARGS, "--set", "output.checkpoint_every=200"], out)
        wait_for_first_step(proc)
        # within the first half of the reference's loop time: runs vary by
        # 1.6x between spells of the VM, and a signal after the loop is the
        # business of test_a_stop_signal_after_the_run_changes_nothing
        delay = rng.uniform(0.0, 0.5 * loop_seconds)
        time.sleep(delay)
        for pid in ranks_of(proc) if target == "ranks" else [proc.pid]:
            os.kill(pid, sig)
        _, stderr = proc.communicate(timeout=120)
        print(f"trial {trial}: {sig.name} to the {target} {delay:.2f} s into the loop: exit {proc.returncode}")
        assert proc.returncode in ((0, 4, 1) if sig == signal.SIGTERM and target == "mpirun"
                                   else (0, 4)), stderr[-3000:]
        with h5py.File(out / "result.h5", "r") as f:  # readable after the stop
            assert "frames" in f and len(f["frames"]) >= 1
        if proc.returncode != 0:
            stopped += 1
            assert stderr.count(f"stopped by {signal.Signals(sig).name}") == 1, stderr
            ckpt = re.search(r"--restart (\S+)", stderr).group(1)
            res = run_psph(["--restart", ckpt, "--quiet"], ranks=1 + trial % 2, timeout=600)
            assert res.returncode == 0, res.stderr[-3000:]
        assert_same_results(result, out / "result.h5")
    assert stopped >= 3, "the signals came too late to interrupt the runs"


def test_a_stop_signal_to_one_rank_stops_the_whole_job(reference, tmp_path):
    """SIGTERM to one rank only (a user's kill of one pid): the ranks agree
    on the stop over an Allreduce of their flags, so every rank checkpoints
    the same step and the job exits 4; the run then continues to the
    uninterrupted result.  Taking each rank's own flag (no reduction) hung
    the job: the signalled rank stopped while the other went on to its next
    collective."""
    result, _ = reference
    out = tmp_path / "one"
    proc = launch(ARGS, out)
    wait_for_first_step(proc)
    os.kill(ranks_of(proc)[-1], signal.SIGTERM)
    try:
        _, stderr = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        kill_job(proc)
        _, stderr = proc.communicate()
        pytest.fail(f"the job hung, still running 120 s after the signal\n{stderr[-3000:]}")
    assert proc.returncode == 4, stderr[-3000:]
    assert stderr.count("stopped by SIGTERM") + stderr.count("stopped by a signal on another rank") == 1, stderr
    ckpt = re.search(r"--restart (\S+)", stderr).group(1)
    assert list_checkpoints(out / "checkpoints") == [Path(ckpt)]
    res = run_psph(["--restart", ckpt, "--quiet"], ranks=2, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert_same_results(result, out / "result.h5")


@pytest.mark.parametrize("target, sig, launcher", [("mpirun", signal.SIGUSR1, "python -m psph"),
                                                   ("ranks", signal.SIGTERM, "python -m psph"),
                                                   ("ranks", signal.SIGTERM, "psph script")])
def test_a_stop_signal_after_the_run_changes_nothing(tmp_path, target, sig, launcher):
    """A stop signal that arrives once the run is done (as rank 0 prints its
    last line: MPI_Finalize and the interpreter's exit are still to come)
    leaves a finished run: exit code 0 and the complete result file.  Found
    by the random test above: with Python's default actions back for the
    interpreter's exit, such a signal killed the job (exit 138).  The same
    holds when the job is started through the ``psph`` console script."""
    out = tmp_path / "late"
    proc = launch(["hydrostatic", "--max-steps", "20", "--set", "output.interval=0.01"], out,
                  launcher=launcher)
    wait_for_first_step(proc)
    pids = ranks_of(proc) if target == "ranks" else [proc.pid]
    for line in proc.stdout:
        if line.startswith("# done"):
            break
    else:
        raise AssertionError("the run ended without its last line")
    for pid in pids:
        os.kill(pid, sig)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr[-3000:]
    with h5py.File(out / "result.h5", "r") as f:
        assert f["diagnostics"]["step"][-1] == 20


def test_sigkill_mid_checkpoint_leaves_the_previous_one_usable(tmp_path):
    """A checkpoint every step (so most kills land inside a write); the
    result file is not written between checkpoints (frames and diagnostics
    at the start and the end only), so only checkpoint writes are hit."""
    quiet_output = ["--set", "output.interval=1", "--set", "output.diagnostics_every=100000"]
    args = ["dam_break", "--max-steps", "400", *quiet_output]
    ref = run_psph([*args, "--out", str(tmp_path / "ref"), "--quiet"], timeout=600)
    assert ref.returncode == 0, ref.stderr[-3000:]
    rng = random.Random(SEED)
    for attempt in range(20):
        out = tmp_path / f"k{attempt}"
        proc = launch([*args, "--set", "output.checkpoint_every=1",
                       "--set", "output.checkpoint_keep=2"], out)
        wait_for_first_step(proc)
        time.sleep(rng.uniform(0.2, 1.0))
        for pid in ranks_of(proc):
            os.kill(pid, signal.SIGKILL)
        proc.communicate(timeout=60)
        # killed while writing one, with an earlier one complete (a kill inside
        # the very first write leaves no previous checkpoint to continue from)
        if list((out / "checkpoints").glob("*.tmp")) and list_checkpoints(out / "checkpoints"):
            print(f"attempt {attempt}: killed inside a checkpoint write")
            break
    else:
        pytest.fail("no kill landed inside a checkpoint write after a complete one in 20 attempts")
    latest = list_checkpoints(out / "checkpoints")[-1]
    res = run_psph(["--restart", str(latest), "--quiet"], ranks=2, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert_same_results(tmp_path / "ref" / "result.h5", out / "result.h5")


DUPLICATE = r"""
import os, signal, time
from psph.stop import DUPLICATE_SECONDS, StopRequest
with StopRequest() as stop:
    os.kill(os.getpid(), signal.SIGUSR1)
    os.kill(os.getpid(), signal.SIGUSR1)  # the same request delivered twice
    time.sleep(0.01)
    print("stop requested by", stop.signal_name, flush=True)
    time.sleep(2 * DUPLICATE_SECONDS)
    os.kill(os.getpid(), signal.SIGUSR1)  # a second request: the signal's usual action
    time.sleep(5)
print("NOT REACHED", flush=True)
"""


ANOTHER_SIGNAL = r"""
import os, signal, time
from psph.stop import StopRequest
with StopRequest() as stop:
    os.kill(os.getpid(), signal.SIGUSR1)
    os.kill(os.getpid(), signal.SIGTERM)  # another signal at once: not a copy of the first
    time.sleep(0.01)
    print("SURVIVED", stop.signal_name, flush=True)
"""


def test_another_signal_straight_after_the_first_takes_its_usual_action():
    """Only the *same* signal within DUPLICATE_SECONDS is one request
    delivered twice (psph.stop); a different one, however soon, is a second
    request and takes its usual action: SIGTERM kills the process."""
    res = subprocess.run([sys.executable, "-c", ANOTHER_SIGNAL], capture_output=True, text=True,
                         timeout=60, cwd=str(ROOT))
    assert "SURVIVED" not in res.stdout and res.returncode == -signal.SIGTERM, (res.returncode, res.stderr)


def test_a_signal_delivered_twice_is_one_stop_request():
    """`timeout -s USR1 ... mpirun` reaches each rank twice (directly, as one
    of mpirun's process group, and forwarded by mpirun) within milliseconds:
    one request; the same signal again later still takes its usual action."""
    res = subprocess.run([sys.executable, "-c", DUPLICATE], capture_output=True, text=True,
                         timeout=60, cwd=str(ROOT))
    assert "stop requested by SIGUSR1" in res.stdout, res.stderr
    assert "NOT REACHED" not in res.stdout and res.returncode == -signal.SIGUSR1


@pytest.mark.parametrize("ignore_after", [False, True])
def test_the_stop_handlers_leave_as_asked(ignore_after):
    """In the handlers' scope a stop signal is a request; after it, the
    previous handlers are back, or with ignore_after (the CLI's exit, from
    MPI_Finalize on) the stop signals are ignored.  Deterministic, unlike
    the race in test_a_stop_signal_after_the_run_changes_nothing."""
    before = {s: signal.getsignal(s) for s in STOP_SIGNALS}
    try:
        with StopRequest(ignore_after=ignore_after) as stop:
            assert all(signal.getsignal(s) == stop._handle for s in STOP_SIGNALS)
        after = {s: signal.getsignal(s) for s in STOP_SIGNALS}
        assert after == ({s: signal.SIG_IGN for s in STOP_SIGNALS} if ignore_after else before)
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)


def test_reentering_the_stop_handlers_puts_the_previous_ones_back_on_leaving():
    """Re-entering an active instance is a no-op (the CLI's instance is also
    the time loop's): leaving both scopes restores the handlers from before
    the outer one, not the instance's own handler."""
    before = {s: signal.getsignal(s) for s in STOP_SIGNALS}
    try:
        stop = StopRequest()
        with stop:
            with stop:
                assert all(signal.getsignal(s) == stop._handle for s in STOP_SIGNALS)
            assert all(signal.getsignal(s) == stop._handle for s in STOP_SIGNALS)  # still the outer scope
        assert {s: signal.getsignal(s) for s in STOP_SIGNALS} == before
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)


class _AlreadyRequested(StopRequest):
    """A stop request that came before the first step."""

    @property
    def requested(self) -> bool:
        return True


@pytest.mark.parametrize("max_steps, stops", [(1, False), (3, True)])
def test_a_stop_asked_for_in_the_last_step_finishes_the_run(tmp_path, max_steps, stops):
    """The stop is seen after step 1.  A run that ends there is done: it
    finishes (exit 0), where it once stopped with exit 4 and a --restart
    command that restart then refused (nothing left to run).  A run with
    steps left stops (the control: the request does stop a run)."""
    cfg = case_config("hydrostatic", run={"max_steps": max_steps})
    if stops:
        with pytest.raises(StopRequested, match="after step 1 "):
            run_case(cfg, Comm(), tmp_path, quiet=True, stop=_AlreadyRequested())
    else:
        run_case(cfg, Comm(), tmp_path, quiet=True, stop=_AlreadyRequested())
    with h5py.File(tmp_path / "result.h5", "r") as f:
        assert f["diagnostics/step"][-1] == 1


INTERRUPT_ON_RANK_1 = r"""
import sys
from mpi4py import MPI
import psph.solver as solver
from psph.__main__ import console_main

real_check = solver.check_state


def check_state(dom, owned, prm, calls=[0]):
    calls[0] += 1
    if MPI.COMM_WORLD.Get_rank() == 1 and calls[0] == 5:
        raise KeyboardInterrupt  # as a second Ctrl-C that reached rank 1 alone
    return real_check(dom, owned, prm)


solver.check_state = check_state
sys.argv = ["psph", *sys.argv[1:]]
sys.exit(console_main())
"""


SIGNAL_AT_STEP_2 = r"""
import os, signal, sys
import psph.solver as solver
from psph.__main__ import console_main

real_check = solver.check_state
SIGNAL = signal.Signals[sys.argv[1]]


def check_state(dom, owned, prm, calls=[0]):
    calls[0] += 1
    if calls[0] == 2:
        os.kill(os.getpid(), SIGNAL)  # as a batch system's stop, or a first Ctrl-C
    return real_check(dom, owned, prm)


solver.check_state = check_state
sys.argv = ["psph", *sys.argv[2:]]
sys.exit(console_main())
"""


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_a_stop_is_reported_as_a_stop_not_as_an_error(tmp_path, sig):
    """A serial run signalled in its second step (injected there, so the
    moment is not a race) stops with exit 4 and one line on stderr saying
    "psph: stopped by ...", without the "error:" of a failure: the run did
    what was asked and can be continued (README: exit codes)."""
    res = run_job([sys.executable, "-c", SIGNAL_AT_STEP_2, sig, "hydrostatic", "--max-steps", "50",
                   "--quiet", "--out", str(tmp_path / "run")], 120, env=mpi_env(), cwd=str(tmp_path))
    assert res.returncode == StopRequested.exit_code == 4, res.stderr[-3000:]
    assert res.stderr.startswith(f"psph: stopped by {sig} after step 2 "), res.stderr
    assert res.stderr.count("\n") == 1, res.stderr
    assert "error:" not in res.stderr and "Traceback" not in res.stderr


INTERRUPT_SERIAL = r"""
import sys
import psph.solver as solver
from psph.__main__ import console_main

real_check = solver.check_state


def check_state(dom, owned, prm, calls=[0]):
    calls[0] += 1
    if calls[0] == 5:
        raise KeyboardInterrupt  # as a second Ctrl-C while a stop is pending
    return real_check(dom, owned, prm)


solver.check_state = check_state
sys.argv = ["psph", *sys.argv[1:]]
sys.exit(console_main())
"""


def test_an_interrupt_of_a_serial_run_exits_130(tmp_path):
    """The serial twin of the test below: a KeyboardInterrupt (a second
    Ctrl-C) ends the process with exit code 130, as a shell reports a
    SIGINT death (README), and the one line "psph: interrupted"."""
    cmd = [sys.executable, "-c", INTERRUPT_SERIAL, "hydrostatic", "--max-steps", "50", "--quiet",
           "--out", str(tmp_path / "run")]
    res = run_job(cmd, 120, env=mpi_env(), cwd=str(tmp_path))
    assert res.returncode == 130, res.stderr[-3000:]
    assert res.stderr == "psph: interrupted\n", res.stderr


def test_an_interrupt_on_one_rank_ends_the_whole_job(tmp_path):
    """The first Ctrl-C asks for a stop; a second one interrupts.  When it
    reached one rank only, that rank left for MPI_Finalize while the other
    waited in the next collective: a hang (3 of 5 tries with two SIGINTs
    0.3 s apart to one rank).  Now the interrupted rank aborts the job:
    exit 130, said once.  (The interrupt is injected at step 5 of rank 1,
    as real signal timing would make the test a race.)"""
    cmd = ["mpirun", "-n", "2", "--oversubscribe", sys.executable, "-c", INTERRUPT_ON_RANK_1,
           "hydrostatic", "--max-steps", "50", "--quiet", "--out", str(tmp_path)]
    try:
        res = run_job(cmd, 120, env=mpi_env(), cwd=str(tmp_path))
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"the job hung: still running after {exc.timeout} s")
    assert res.returncode == 130, res.stderr[-3000:]
    assert res.stderr.count("psph: interrupted on rank 1") == 1, res.stderr
