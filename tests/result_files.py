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


def assert_same_results(path_a, path_b) -> dict:
    """Every dataset (frames, diagnostics, body history) equal bit for bit,
    in the same order and with the same dtype; the same frames at the same
    times and steps.  Returns the datasets of ``path_a``."""
    ref, _, ref_frames = datasets(path_a)
    got, _, got_frames = datasets(path_b)
    assert sorted(got) == sorted(ref)
    assert any(k.startswith("frames/") for k in ref) and "diagnostics/step" in ref
    for name in ref:
        assert got[name].dtype == ref[name].dtype, name
        assert np.array_equal(got[name], ref[name]), name
    assert got_frames == ref_frames
    return ref
