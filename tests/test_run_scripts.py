"""The run/ scripts' handling of failures, stops and arguments: a study whose
run fails ends before its document is rewritten (run/study_lib.sh), a stop of
one of two runs side by side stops the other, and run/demo refuses the
options that would make it plot another run than its own.

The scripts run in a stand-in checkout (a copy of the scripts, a run/setup
that does nothing): with this test's interpreter as .venv/bin/python, where
the runs must be real psph runs, or with a stand-in of psph that only logs,
waits and stops, where the scripts' loops are the subject."""
from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT, mpi_env, run_job

# A stand-in for .venv/bin/python: "-m psph ... --out DIR" logs its start
# (label, pid, numba cache), waits FAKE_RUN_SECONDS and ends, or on SIGTERM
# logs the stop and exits 4 as psph does; anything else (the benchmark, the
# postproc script) does nothing.
FAKE_PSPH = """#!/usr/bin/env bash
[ "$1 $2" = "-m psph" ] || exit 0
prev=""
for a; do [ "$prev" = --out ] && out=$a; prev=$a; done
label=${out##*/}
echo "start $label $$ ${NUMBA_CACHE_DIR##*/}" >> "$FAKE_LOG"
sleep "${FAKE_RUN_SECONDS:-0}" &
trap 'kill $!; echo "stop $label" >> "$FAKE_LOG"; exit 4' TERM
wait $!
echo "end $label" >> "$FAKE_LOG"
"""


def stand_in_checkout(tmp_path: Path, python: str | None = None) -> Path:
    """run/'s study and demo scripts copied into tmp_path/checkout, with a
    run/setup that does nothing and a .venv/bin/python: ``python`` (a
    script's text), else one that runs this test's interpreter (so the runs
    use the psph under test, also in the mutation sweep's clone)."""
    co = tmp_path / "checkout"
    (co / "run").mkdir(parents=True)
    for name in ("study_lib.sh", "compare_density", "floating_body_study", "demo"):
        shutil.copy(ROOT / "run" / name, co / "run" / name)
    (co / "run" / "setup").write_text("exit 0\n")
    exe = co / ".venv" / "bin" / "python"
    exe.parent.mkdir(parents=True)
    exe.write_text(python or f'#!/bin/sh\nexec {shlex.quote(sys.executable)} "$@"\n')
    exe.chmod(0o755)
    return co


@pytest.mark.parametrize("arg", ["--out=elsewhere", "--ou", "--show", "--show-config", "-h",
                                 "--help", "--restart", "--re", "--list", "--version"])
def test_demo_refuses_options_that_would_plot_another_run(arg, tmp_path):
    co = stand_in_checkout(tmp_path, FAKE_PSPH)
    bin_dir = tmp_path / "bin"  # an mpirun that only notes it was started
    bin_dir.mkdir()
    (bin_dir / "mpirun").write_text(f"#!/bin/sh\ntouch {shlex.quote(str(tmp_path / 'mpirun-started'))}\n")
    (bin_dir / "mpirun").chmod(0o755)
    env = dict(mpi_env(), PATH=f"{bin_dir}:{mpi_env()['PATH']}")
    proc = run_job(["bash", str(co / "run" / "demo"), arg, str(tmp_path / "x")], timeout=60, env=env)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert f"run/demo: {arg} is not for the demo" in proc.stderr
    assert not (tmp_path / "mpirun-started").exists()


def study_script(checkout: Path, study: Path) -> str:
    """A study of three short runs: one that ends, one that blows up (a
    density guard band far inside what the hydrostatic start reaches), one
    given a bad value; with run/study_lib.sh's steps in run/compare_density's
    order, the document step an echo."""
    quick = "hydrostatic --dx 0.05 --end-time 0.05 --set output.interval=0.01"
    return f"""set -euo pipefail
source {shlex.quote(str(checkout / "run" / "study_lib.sh"))}
study_start out/unused {shlex.quote(str(study))}
study_run "$SLOT" good {quick}
study_run "$SLOT" blows {quick} --set numerics.cfl=1.0 --set guard.density_max=1.0105
study_run "$SLOT" bad {quick} --set density.correction=bogus
stop_if_stopped
fail_if_failed
echo WRITING THE DOCUMENT
"""


def test_a_failed_study_run_ends_the_study_before_its_document(tmp_path):
    study = tmp_path / "study"
    stale = study / "bad" / "result.h5"  # an earlier study's result of the failing run's label
    stale.parent.mkdir(parents=True)
    stale.write_bytes(b"of an earlier study")
    env = mpi_env()
    # the study's run gets the cache $NUMBA_CACHE_DIR/shard$SLOT: this shard's own, warm
    cache = Path(env.get("NUMBA_CACHE_DIR") or tmp_path / "numba" / "shard0")
    match = re.fullmatch(r"shard(\d+)", cache.name)
    env["NUMBA_CACHE_DIR"], env["SLOT"] = (str(cache.parent), match.group(1)) if match else (str(cache), "0")
    script = tmp_path / "study.sh"
    script.write_text(study_script(stand_in_checkout(tmp_path), study))
    proc = run_job(["bash", str(script)], timeout=600, env=env)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "WRITING THE DOCUMENT" not in proc.stdout
    assert "runs failed: bad (exit 2); the study's document is not rewritten" in proc.stderr
    assert "run blows blew up (the document reports it)" in proc.stderr
    assert (study / "good" / "result.h5").is_file() and (study / "blows" / "blowup.h5").exists()
    assert not stale.exists(), "the failed run's label kept an earlier study's result"
    assert not (study / ".stopped").exists()


def fake_study(tmp_path: Path, script: str, **extra: str) -> tuple[list[str], Path, dict]:
    """(command, log, environment) of run/SCRIPT in a stand-in checkout whose
    runs are FAKE_PSPH's, each lasting 60 s unless stopped (or as long as
    ``extra``'s FAKE_RUN_SECONDS says; ``extra`` goes into the environment)."""
    co = stand_in_checkout(tmp_path, FAKE_PSPH)
    log = tmp_path / "runs.log"
    log.touch()
    env = dict(mpi_env(), FAKE_LOG=str(log), FAKE_RUN_SECONDS="60", STOP_GRACE="1",
               NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    env.update(extra)
    return ["bash", str(co / "run" / script), str(tmp_path / "study")], log, env


def starts(log: Path) -> list[list[str]]:
    return [line.split()[1:] for line in log.read_text().splitlines() if line.startswith("start")]


# either of the two runs that start side by side, the script itself (as a
# Ctrl-C, which reaches all of them, would: its trap marks the stop), or the
# script and the subshells that run its jobs, without the runs (as a
# pkill -f of the script's path does)
@pytest.mark.parametrize("script, signalled", [("compare_density", "hydro_none"),
                                               ("compare_density", "hydro_delta"),
                                               ("compare_density", "the script"),
                                               ("compare_density", "the script's processes"),
                                               ("floating_body_study", "L60_paei"),
                                               ("floating_body_study", "L30_paei"),
                                               ("floating_body_study", "the script"),
                                               ("floating_body_study", "the script's processes")])
def test_a_sigterm_to_one_of_two_study_runs_stops_both_and_the_study(tmp_path, script, signalled):
    cmd, log, env = fake_study(tmp_path, script)
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 30
        while len(starts(log)) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        pair = starts(log)
        assert len(pair) == 2, log.read_text()
        # side by side, each compiling into a numba cache of its own
        assert sorted(cache for _, _, cache in pair) == ["shard0", "shard1"]
        pids = {label: int(pid) for label, pid, _ in pair}
        if signalled == "the script's processes":
            subprocess.run(["pkill", "-TERM", "-f", re.escape(cmd[1])], check=True)
        else:
            os.kill(proc.pid if signalled == "the script" else pids[signalled], signal.SIGTERM)
        try:  # the runs last 60 s unless stopped; STOP_GRACE is 1 s
            out, err = proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            pytest.fail(f"the study went on after one run was stopped: {log.read_text()}")
    finally:
        if proc.poll() is None:
            subprocess.run(["pkill", "-KILL", "-s", str(proc.pid)], check=False)
            proc.communicate()
    assert proc.returncode == 130, out + err
    assert "stopped by a signal" in err
    stops = sorted(line for line in log.read_text().splitlines() if line.startswith("stop"))
    assert stops == sorted(f"stop {label}" for label, _, _ in pair)
    assert len(starts(log)) == 2, "a run started after the stop"


# study_run in a job of its own, as the study scripts run it, with its
# removal of the old run's folder held up (a function named rm) so that a
# SIGTERM lands before psph starts
STUDY_RUN_HARNESS = """set -euo pipefail
source "$CHECKOUT/run/study_lib.sh"
study=$STUDY py="$CHECKOUT/.venv/bin/python" numba_cache=$NUMBA_CACHE_DIR
rm() { echo "removing" >> "$FAKE_LOG"; sleep 2; command rm "$@"; }
study_run 0 hydro_none hydrostatic &
job=$!
until grep -q removing "$FAKE_LOG"; do sleep 0.05; done
kill -TERM "$job"
wait "$job" || true
"""


def test_a_sigterm_to_a_study_run_before_psph_starts_stops_the_study(tmp_path):
    """The subshell that runs a study's run takes a SIGTERM that comes before
    psph starts as the study's stop: no run starts, and the study is marked
    stopped (rather than the subshell dying with its run neither done nor
    reported)."""
    cmd, log, env = fake_study(tmp_path, "compare_density")  # its checkout, log and runs
    study = Path(cmd[2])
    study.mkdir()
    env.update(CHECKOUT=str(Path(cmd[1]).parents[1]), STUDY=str(study))
    proc = subprocess.run(["bash", "-c", STUDY_RUN_HARNESS], env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert starts(log) == [], "a run started after the stop"
    assert (study / ".stopped").exists()


def test_compare_density_refuses_an_only_that_selects_no_run(tmp_path):
    cmd, log, env = fake_study(tmp_path, "compare_density", ONLY="zz")
    proc = run_job(cmd, timeout=60, env=env)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "ONLY=zz starts no run's label" in proc.stderr
    assert starts(log) == []


def compare_density_labels() -> list[str]:
    """The labels of run/compare_density's runs, from its table of runs."""
    text = (ROOT / "run" / "compare_density").read_text()
    return re.findall(r'^  "(\w[\w.]*)\s', text, flags=re.MULTILINE)


def test_compare_density_refuses_a_part_of_a_study_whose_other_results_are_absent(tmp_path):
    labels = compare_density_labels()
    assert "hydro_none" in labels and "dam_paei" in labels
    cmd, log, env = fake_study(tmp_path, "compare_density", ONLY="dam_paei", FAKE_RUN_SECONDS="0")
    study = Path(cmd[-1])
    for label in labels:  # an earlier whole study, but for one run
        if label != "hydro_delta":
            (study / label).mkdir(parents=True)
            (study / label / "result.h5").touch()
    proc = run_job(cmd, timeout=60, env=env)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "the others' results are not there (hydro_delta)" in proc.stderr
    assert starts(log) == []
    # with it there, the part is rerun, and only that
    (study / "hydro_delta").mkdir()
    (study / "hydro_delta" / "result.h5").touch()
    proc = run_job(cmd, timeout=60, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    # ONLY is a prefix: dam_paei and dam_paei_linear (started two at a time, in either order)
    assert sorted(label for label, _, _ in starts(log)) == sorted(
        label for label in labels if label.startswith("dam_paei")) == ["dam_paei", "dam_paei_linear"]
