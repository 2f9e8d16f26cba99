"""Comparing result files dataset by dataset (rank-count and restart tests)."""
from __future__ import annotations

import h5py
import numpy as np

NOT_RESULTS = {"wall_time"}  # wall-clock time is not a result


def datasets(path) -> tuple[dict, dict, dict]:
    """(datasets by path, root attributes, attributes of every frame)."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and name.split("/")[-1] not in NOT_RESULTS:
                out[name] = obj[()]
        f.visititems(visit)
        attrs = dict(f.attrs)
        frame_attrs = {k: dict(f["frames"][k].attrs) for k in f["frames"]}
    return out, attrs, frame_attrs


def assert_well_ordered(path) -> None:
    """The frames' times and steps, and each time series' steps (or times),
    strictly increase: no frame or record written twice (two files that
    both repeat their last record compare equal); the wall time never runs
    backwards (a restart continues the clock)."""
    with h5py.File(path, "r") as f:
        keys = sorted(f["frames"])
        for attr in ("time", "step"):
            values = np.array([f["frames"][k].attrs[attr] for k in keys])
            assert np.all(np.diff(values) > 0), (path, attr, values[-5:])
        for name, group in f.items():
            if name == "frames" or not isinstance(group, h5py.Group):
                continue
            order = group["step"][()] if "step" in group else group["time"][()]
            assert np.all(np.diff(order) > 0), (path, name, order[-5:])
            if "wall_time" in group:
                assert np.all(np.diff(group["wall_time"][()]) >= 0), (path, name)


def assert_same_results(path_a, path_b) -> dict:
    """Every dataset (frames, diagnostics, body history) equal bit for bit,
    in the same order and with the same dtype; the same frames at the same
    times and steps; both files well ordered (:func:`assert_well_ordered`).
    Returns the datasets of ``path_a``."""
    for path in (path_a, path_b):
        assert_well_ordered(path)
    ref, _, ref_frames = datasets(path_a)
    got, _, got_frames = datasets(path_b)
    assert sorted(got) == sorted(ref)
    assert any(k.startswith("frames/") for k in ref) and "diagnostics/step" in ref
    for name in ref:
        assert got[name].dtype == ref[name].dtype, name
        assert np.array_equal(got[name], ref[name]), name
    assert got_frames == ref_frames
    return ref
