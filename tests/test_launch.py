"""A launch whose MPI world is not the launcher's is refused in every process.

mpi4py built against another MPI than the launcher's makes each process of
``mpirun -n 2`` a one-process world: the case would run twice, both copies
as rank 0.  The launchers tell their processes how many they started
(OMPI_COMM_WORLD_SIZE, PMI_SIZE); a mismatch is a LaunchError.  Such a build
is not available here, so the CLI tests below set the launcher's variable
to a count MPI does not have: a serial process told it is one of 2, and the
2 ranks of a real mpirun told they are 3 of 3.
"""
from __future__ import annotations

import sys

import pytest

from conftest import mpi_env, run_job, run_psph
from psph.errors import LaunchError
from psph.parallel.environment import check_world_size, launcher_world_size

LIBRARY = "Some MPI v1.2.3, built today\x00"


def test_the_launchers_count_comes_from_open_mpi_first_then_pmi():
    assert launcher_world_size({}) is None
    assert launcher_world_size({"PMI_SIZE": "3"}) == ("PMI_SIZE", 3)
    assert launcher_world_size({"OMPI_COMM_WORLD_SIZE": "2", "PMI_SIZE": "3"}) == ("OMPI_COMM_WORLD_SIZE", 2)
    assert launcher_world_size({"OMPI_COMM_WORLD_SIZE": "", "PMI_SIZE": "x"}) is None


@pytest.mark.parametrize("environ, size", [({}, 1), ({}, 4), ({"OMPI_COMM_WORLD_SIZE": "2"}, 2),
                                            ({"PMI_SIZE": "1"}, 1)])
def test_a_world_the_launcher_agrees_with_passes(environ, size):
    check_world_size(size, LIBRARY, environ)


def test_a_world_of_one_under_a_launcher_of_two_is_refused_naming_both_counts_and_the_library():
    with pytest.raises(LaunchError) as err:
        check_world_size(1, LIBRARY, {"OMPI_COMM_WORLD_SIZE": "2"})
    message = str(err.value)
    assert "started 2 processes (OMPI_COMM_WORLD_SIZE=2) but MPI sees 1" in message
    assert "Some MPI v1.2.3, built today)" in message  # the first line, without its NUL
    assert "\x00" not in message


def test_the_cli_refuses_a_serial_process_the_launcher_counts_as_one_of_two(tmp_path):
    out = tmp_path / "run"
    r = run_psph(["hydrostatic", "--max-steps", "2", "--out", str(out)], timeout=120,
                 env=dict(mpi_env(), PMI_SIZE="2"))
    assert r.returncode == LaunchError.exit_code == 1, r.stderr
    assert r.stderr.strip().splitlines() == [r.stderr.strip()], r.stderr  # one line, no traceback
    assert "psph: error: the launcher started 2 processes (PMI_SIZE=2) but MPI sees 1" in r.stderr
    assert r.stdout == "" and not out.exists()  # refused before the config echo or any output


def test_every_rank_of_a_real_job_refuses_it_and_none_hangs(tmp_path):
    out = tmp_path / "run"
    # mpirun sets OMPI_COMM_WORLD_SIZE=2 in each rank's environment; env puts 3 in its place
    r = run_job(["mpirun", "-n", "2", "--oversubscribe", "env", "OMPI_COMM_WORLD_SIZE=3",
                 sys.executable, "-m", "psph", "hydrostatic", "--max-steps", "2", "--out", str(out)],
                timeout=120, env=mpi_env(), cwd=tmp_path)
    assert r.returncode != 0
    refusals = [line for line in r.stderr.splitlines()
                if line.startswith("psph: error: the launcher started 3 processes "
                                   "(OMPI_COMM_WORLD_SIZE=3) but MPI sees 2")]
    assert len(refusals) == 2, r.stderr  # one from each rank
    assert "Traceback" not in r.stderr and not out.exists()
