"""What a run that died, or was stopped and continued, leaves in its output
folder must not mislead the next reader: an XDMF sidecar indexing frames
the rewritten result file no longer holds, a stop checkpoint older than the
finished run's end, Open MPI's lock files beside the HDF5 files."""
import os

import h5py
import pytest

import psph.runner
from physics_runs import case_config
from psph.errors import ConfigError, StopRequested
from psph.folders import MPI_IO_LOCK, prepare_output
from psph.io.checkpoint import list_checkpoints
from psph.parallel.comm import Comm
from psph.runner import run_case
from psph.stop import StopRequest


class _StopAtOnce(StopRequest):
    """A stop request that came before the first step (the run stops after it)."""

    @property
    def requested(self) -> bool:
        return True


def test_a_rewritten_result_file_loses_its_old_sidecar_until_the_run_ends(tmp_path, monkeypatch):
    """A run that dies before its end (here: the end's sidecar writer taken
    out) must not leave the earlier run's result.xmf, whose grids name
    frames and sizes the new file does not have (VTK's reader crashed on
    one); the same for a restart, which cuts the file back."""
    cfg = case_config("hydrostatic", run={"max_steps": 3}, output={"checkpoint_every": 3})
    run_case(cfg, Comm(), tmp_path, quiet=True)
    sidecar = tmp_path / "result.xmf"
    assert sidecar.is_file()  # the control: a run that ends writes it
    monkeypatch.setattr(psph.runner, "write_xdmf", lambda path: None)
    longer = case_config("hydrostatic", run={"max_steps": 5}, output={"checkpoint_every": 3})
    run_case(longer, Comm(), tmp_path, quiet=True, restart=tmp_path / "checkpoints" / "step_00000003.h5")
    assert not sidecar.exists()
    (tmp_path / "fresh").mkdir()
    (tmp_path / "fresh" / "result.xmf").write_text("<Xdmf>an earlier run's</Xdmf>\n")
    run_case(case_config("hydrostatic", run={"max_steps": 2}), Comm(), tmp_path / "fresh", quiet=True)
    assert not (tmp_path / "fresh" / "result.xmf").exists()


def test_the_sidecar_can_be_rewritten_from_the_result_file(tmp_path):
    from psph.io.xdmf import main
    run_case(case_config("hydrostatic", run={"max_steps": 2}), Comm(), tmp_path, quiet=True)
    made = (tmp_path / "result.xmf").read_text()
    (tmp_path / "result.xmf").unlink()
    assert main([str(tmp_path / "result.h5")]) == 0
    assert (tmp_path / "result.xmf").read_text() == made
    assert main([str(tmp_path / "missing.h5")]) == 2


def test_a_stopped_run_continued_to_its_end_checkpoints_its_end(tmp_path):
    """Without checkpointing (output.checkpoint_every = 0) a stop still
    writes a checkpoint; once the run is continued to its end, that one is
    stale: a fresh run into the folder was refused with the advice to
    continue from it, which would cut the finished result back.  The end
    of such a run is now checkpointed too, so the newest is the end."""
    cfg = case_config("hydrostatic", run={"max_steps": 4})
    with pytest.raises(StopRequested, match="after step 1 "):
        run_case(cfg, Comm(), tmp_path, quiet=True, stop=_StopAtOnce())
    folder = tmp_path / "checkpoints"
    assert [p.name for p in list_checkpoints(folder)] == ["step_00000001.h5"]
    run_case(cfg, Comm(), tmp_path, quiet=True, restart=folder / "step_00000001.h5")
    assert [p.name for p in list_checkpoints(folder)] == ["step_00000001.h5", "step_00000004.h5"]
    with h5py.File(tmp_path / "result.h5", "r") as f:
        assert f["diagnostics/step"][-1] == 4
    with pytest.raises(ConfigError, match="step_00000004.h5"):
        prepare_output(tmp_path, fresh=True)
    # the control: a run without checkpointing that is not stopped writes none
    run_case(cfg, Comm(), tmp_path / "plain", quiet=True)
    assert list_checkpoints(tmp_path / "plain" / "checkpoints") == []


def test_open_mpi_lock_files_of_a_killed_run_are_removed(tmp_path):
    """The pattern is Open MPI's: an HDF5 file open with the mpio driver has
    its NAME-<jobid>-<pid>.lock beside it (removed on close, left by a kill)."""
    live = tmp_path / "live.h5"
    with h5py.File(live, "w", driver="mpio", comm=Comm().mpi):
        made = [p.name for p in tmp_path.iterdir() if p.name.startswith("live.h5-")]
    assert len(made) == 1 and MPI_IO_LOCK.fullmatch(made[0]), made
    out = tmp_path / "out"
    (out / "checkpoints").mkdir(parents=True)
    stale = [out / "result.h5-1939341313-8042.lock", out / "blowup.h5.tmp-5-6.lock",
             out / "checkpoints" / "step_00000010.h5.tmp-638910465-19183.lock"]  # written as .tmp
    kept = [out / "result.h5.lock", out / "notes-1-2.lock", out / "checkpoints" / "x.h5-a-2.lock"]
    for p in stale + kept:
        p.write_text("")
    lock = prepare_output(out, fresh=True)
    lock.close()
    assert not any(p.exists() for p in stale) and all(p.exists() for p in kept)
    assert os.listdir(out / "checkpoints") == ["x.h5-a-2.lock"]
