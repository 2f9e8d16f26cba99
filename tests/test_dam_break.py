"""Dam break at dx = a/40: the surge front against the Koshizuka & Oka (1996)
experiment and the frictionless shallow-water (Ritter 1892) limit.

Ritter's exact solution of the shallow-water equations puts the front at
X = 1 + 2T; every real (non-hydrostatic, finite-depth) collapse is slower, so
it bounds the front from above.  A frictionless SPH front is known to run
ahead of the experiment (bed friction and the gate removal slow the real
one), so the experiment bounds it from below; the measured gap is reported
(see README, Results), and bounded by an independent code's (PySPH) gap."""
import math

import numpy as np
import pytest

from dam_break import (best_time_shift, front_position, max_deviation, reference,  # postproc/
                       surge_front)
from conftest import ROOT
from physics_runs import case_config, run

T_END = 2.75


@pytest.fixture(scope="module")
def front(tmp_path_factory):
    cfg = case_config("dam_break")
    a, g = cfg.tank.water_width, cfg.fluid.gravity
    assert cfg.numerics.dx == pytest.approx(a / 40)
    cfg = case_config("dam_break", run={"end_time": T_END / math.sqrt(2 * g / a)})
    return surge_front(run(cfg, tmp_path_factory.mktemp("dam_break")))


def test_front_starts_at_the_column_and_advances(front):
    T, X = front
    assert T[0] == 0.0 and X[0] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(X) >= -1e-9)
    assert X[-1] > 3.0  # it reaches the last reference point before the wall (X = 3.0 at T = 2.72)


def test_front_between_experiment_and_shallow_water_limit(front):
    T, X = front
    rt, rx = reference()
    keep = (rt > 0) & (rt <= 2.7)
    sim = np.interp(rt[keep], T, X)
    assert np.all(sim <= 1 + 2 * rt[keep])
    assert np.all(sim >= rx[keep] - 0.05)  # 0.05 a: the experiment's reading accuracy
    dev, at = max_deviation(T, X, 2.7, (rt, rx))
    print(f"max |X - X_KO| for T <= 2.7: {dev:.3f} at T = {at:.3f}; with the best delay "
          "dT = {:.3f}: {:.3f}".format(*best_time_shift(T, X, 2.7, (rt, rx))))


def test_front_no_further_from_the_data_than_an_independent_code(front):
    """The upper bound 1 + 2T says nothing once the front nears the far wall
    (X <= 4), so the gap to the experiment is bounded by what an independent
    SPH code makes of the same column at the same resolution: PySPH 1.0b2's
    WCSPH, Adami-Hu-Adams and EDAC schemes at a/40, run on this machine
    (docs/pysph_dam_break/, measured the same way).  A front further from
    the data than all of them (e.g. one driven by the wrong gravity) fails."""
    from front_comparison import read_front
    T, X = front
    rt, rx = reference()
    pysph = {s: max_deviation(*read_front(ROOT / "docs" / "pysph_dam_break" / f"front_{s}_dx025.csv"),
                              2.7, (rt, rx))[0] for s in ("wcsph", "aha", "edac")}
    dev, at = max_deviation(T, X, 2.7, (rt, rx))
    print(f"max |X - X_KO|, T <= 2.7: psph {dev:.3f} a (T = {at:.3f}); PySPH {pysph}")
    assert dev <= max(pysph.values())


def test_best_time_shift_recovers_a_known_delay():
    """A reference that is the run's own curve delayed by s0 (and at rest
    before it) is matched exactly at s = s0 and by nothing else on the grid."""
    T = np.linspace(0.0, 3.0, 301)
    X = 1.0 + 0.4 * T ** 2 / (1.0 + 0.3 * T)
    s0 = 0.35
    rt = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 2.7])
    rx = np.interp(rt - s0, T, X, left=1.0)
    shift, dev = best_time_shift(T, X, 2.7, (rt, rx), step=0.005)
    assert shift == pytest.approx(s0, abs=1e-9) and dev < 1e-12
    assert best_time_shift(T, X, 2.7, (rt, np.interp(rt, T, X)))[0] == 0.0
    assert max_deviation(T, X, 2.7, (rt, rx))[0] > 0.1  # unshifted, the delay shows


def test_front_position_skips_a_tongue_thinner_than_the_depth_asked():
    """Columns 0-14 five particles deep, 15-19 two deep, then a tongue one
    particle thick to column 29: depth 1 finds the tongue's tip, depth 2 the
    edge of the two-deep part, depth 5 that of the five-deep part, and depth 6
    no particle at all."""
    dx = 0.01
    block = [(i * dx, j * dx) for i in range(20) for j in range(5 if i < 15 else 2)]
    tongue = [(i * dx, 0.0) for i in range(20, 30)]
    x = np.array(block + tongue)[:, 0]
    assert front_position(x, dx, 1) == pytest.approx(29.5 * dx, rel=1e-12)
    assert front_position(x, dx, 2) == pytest.approx(19.5 * dx, rel=1e-12)
    assert front_position(x, dx, 5) == pytest.approx(14.5 * dx, rel=1e-12)
    with pytest.raises(ValueError, match="6 particles deep"):
        front_position(x, dx, 6)


def test_front_comparison_reads_csv_fronts_and_their_speed(tmp_path):
    """postproc/front_comparison.py: a T,X CSV with comment lines reads back
    as written, and the speed of a front moving at a constant dX/dT is that
    constant; the data's own speed between the two window points is the
    chord through them."""
    from front_comparison import SPEED_WINDOW, front_speed, read_front

    T = np.linspace(0.0, 3.0, 31)
    X = 1.0 + 1.25 * T
    path = tmp_path / "front.csv"
    path.write_text("# a comment\n# another\nT,X\n"
                    + "".join(f"{float(t)!r},{float(x)!r}\n" for t, x in zip(T, X)))
    T2, X2 = read_front(path)
    assert np.array_equal(T2, T) and np.array_equal(X2, X)
    assert front_speed(T2, X2) == pytest.approx(1.25, rel=1e-12)
    rt, rx = reference()
    t0, t1 = SPEED_WINDOW
    chord = (rx[rt == t1][0] - rx[rt == t0][0]) / (t1 - t0)
    assert front_speed(rt, rx) == pytest.approx(chord, rel=1e-12)
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2\n")
    with pytest.raises(SystemExit) as stop:
        read_front(bad)
    assert stop.value.code == 2  # the message is in tests/test_postproc_input.py


def test_another_reference_front_reads_back_as_written(tmp_path):
    """postproc/dam_break.py --reference: a T,X CSV with comment lines (the
    layout of the Koshizuka & Oka file) reads back as written."""
    T, X = np.array([0.0, 0.5, 1.25]), np.array([1.0, 1.2, 1.75])
    path = tmp_path / "front.csv"
    path.write_text("# a comment\n# another\nT,X\n" + "".join(f"{t},{x}\n" for t, x in zip(T, X)))
    rt, rx = reference(path)
    assert np.array_equal(rt, T) and np.array_equal(rx, X)
