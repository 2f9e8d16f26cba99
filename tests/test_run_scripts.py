"""The run/ scripts' handling of failures and arguments: a study whose run
fails ends before its document is rewritten (run/study_lib.sh), and run/demo
refuses the options that would make it plot another run than its own."""
from __future__ import annotations

import re
import shutil
import sys
from pathlib import Path

import pytest

from conftest import ROOT, mpi_env, run_job


@pytest.mark.parametrize("arg", ["--out=elsewhere", "--ou", "--show", "--show-config", "-h",
                                 "--help", "--restart", "--re", "--list", "--version"])
def test_demo_refuses_options_that_would_plot_another_run(arg, tmp_path):
    # refused before the set-up and the run: nothing is started
    proc = run_job(["bash", str(ROOT / "run" / "demo"), arg, str(tmp_path / "x")], timeout=60)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert f"run/demo: {arg} is not for the demo" in proc.stderr
    assert "[setup]" not in proc.stdout


def study_checkout(tmp_path: Path) -> Path:
    """A stand-in checkout for run/study_lib.sh: its copy, a run/setup that
    does nothing, and a .venv/bin/python that is this test's interpreter (the
    study's runs use the psph under test, also in the mutation sweep's clone)."""
    co = tmp_path / "checkout"
    (co / "run").mkdir(parents=True)
    shutil.copy(ROOT / "run" / "study_lib.sh", co / "run" / "study_lib.sh")
    (co / "run" / "setup").write_text("exit 0\n")
    python = co / ".venv" / "bin" / "python"
    python.parent.mkdir(parents=True)
    python.write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    python.chmod(0o755)
    return co


def study_script(checkout: Path, study: Path) -> str:
    """A study of three short runs: one that ends, one that blows up (a
    density guard band far inside what the hydrostatic start reaches), one
    given a bad value; with run/study_lib.sh's steps in run/compare_density's
    order, the document step an echo."""
    quick = "hydrostatic --dx 0.05 --end-time 0.05 --set output.interval=0.01"
    return f"""set -euo pipefail
source {checkout}/run/study_lib.sh
study_start out/unused {study}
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
    script.write_text(study_script(study_checkout(tmp_path), study))
    proc = run_job(["bash", str(script)], timeout=600, env=env)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "WRITING THE DOCUMENT" not in proc.stdout
    assert "runs failed: bad (exit 2); the study's document is not rewritten" in proc.stderr
    assert "run blows blew up (the document reports it)" in proc.stderr
    assert (study / "good" / "result.h5").is_file() and (study / "blows" / "blowup.h5").exists()
    assert not stale.exists(), "the failed run's label kept an earlier study's result"
    assert not (study / ".stopped").exists()
