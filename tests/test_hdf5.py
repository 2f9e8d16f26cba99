"""HDF5 round trip through the collective writer (one rank)."""
import h5py
import numpy as np
from mpi4py import MPI

from psph.io.hdf5 import ResultWriter, read_attrs, read_frames, read_series


def test_frames_series_and_attrs_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    n = 57
    block = {"gid": np.arange(n), "kind": rng.integers(0, 3, n), "x": rng.normal(size=(n, 2)),
             "v": rng.normal(size=(n, 2)), "rho": rng.normal(size=n), "p": rng.normal(size=n),
             "m": rng.normal(size=n)}
    path = tmp_path / "r.h5"
    w = ResultWriter(path, MPI.COMM_SELF, {"case": "x", "config": "a = 1\n", "n_ranks": 1})
    w.write_frame(0, 0.0, 0, n, 0, block)
    w.write_frame(1, 0.25, 17, n, 0, block)
    for k in range(3000):  # more than one chunk of the time series
        w.record("diagnostics", {"time": 0.1 * k, "step": k})
        if k % 1000 == 999:
            w.flush()
    w.close()
    frames = read_frames(path)
    assert [f["time"] for f in frames] == [0.0, 0.25] and frames[1]["step"] == 17
    for name, arr in block.items():
        np.testing.assert_array_equal(frames[1][name], arr)
    assert frames[1]["kind"].dtype == np.int8 and frames[1]["gid"].dtype == np.int64
    d = read_series(path, "diagnostics")
    np.testing.assert_array_equal(d["step"], np.arange(3000))
    assert read_attrs(path)["config"] == "a = 1\n"
    with h5py.File(path, "r") as f:
        assert f["frames/000001/x"].shape == (n, 2)


def test_resume_records_segments_also_in_a_file_without_them(tmp_path):
    """A restart renews config and n_ranks and appends [step, n_ranks] to
    segments; a file written before segments existed started at step 0 on
    its recorded n_ranks; a later restart from an earlier step replaces the
    segments that began after it, and one from the same step its own row
    (a branch restarted from the checkpoint a continuation started from)."""
    path = tmp_path / "r.h5"
    w = ResultWriter(path, MPI.COMM_SELF, {"config": "old", "n_ranks": 3, "run_id": "R"})
    w.record("diagnostics", {"time": 0.0, "step": 0})
    w.close()
    for step, expect in ((20, [[0, 3], [20, 1]]), (40, [[0, 3], [20, 1], [40, 1]]),
                         (30, [[0, 3], [20, 1], [30, 1]]), (30, [[0, 3], [20, 1], [30, 1]])):
        w = ResultWriter.resume(path, MPI.COMM_SELF, 0, {"diagnostics/time": 1, "diagnostics/step": 1},
                                run_id="R", step=step, attrs={"config": f"at {step}", "n_ranks": 1})
        w.close()
        attrs = read_attrs(path)
        assert attrs["segments"].tolist() == expect and attrs["config"] == f"at {step}"
        assert attrs["n_ranks"] == 1


def test_resume_refuses_lengths_that_miss_a_series_and_changes_nothing(tmp_path):
    """Every series starts at step 0, so a checkpoint must give each one's
    length; one it misses was once deleted.  The refusal, like a series too
    short, comes before any frame is dropped."""
    import pytest

    from psph.errors import OutputError
    path = tmp_path / "r.h5"
    w = ResultWriter(path, MPI.COMM_SELF, {"config": "c", "n_ranks": 1, "run_id": "R"})
    w.file["frames"].create_group("000000")
    w.file["frames"].create_group("000001")
    w.record("diagnostics", {"time": 0.0, "step": 0})
    w.close()
    before = path.read_bytes()
    for lengths, words in (({"diagnostics/time": 1}, "does not give the length of /diagnostics/step"),
                           ({"diagnostics/time": 1, "diagnostics/step": 2}, "fewer than 2 /diagnostics/step")):
        with pytest.raises(OutputError, match=words):
            ResultWriter.resume(path, MPI.COMM_SELF, 1, lengths, run_id="R", step=5,
                                attrs={"config": "d", "n_ranks": 1})
        assert path.read_bytes() == before


def test_a_failed_open_names_the_operating_systems_reason(tmp_path):
    """MPI-IO reports MPI_ERR_OTHER or the like; the message adds the cause."""
    import pytest

    from psph.errors import OutputError
    from psph.io.hdf5 import open_parallel
    with pytest.raises(OutputError, match="the folder says: No such file or directory"):
        open_parallel(tmp_path / "missing" / "r.h5", "w", MPI.COMM_SELF)
    with pytest.raises(OutputError, match="; no such file"):
        open_parallel(tmp_path / "absent.h5", "r", MPI.COMM_SELF)
