"""The benchmark's command line (the timings themselves are benchmarks, not tests)."""
import pytest

from psph.bench import _parse_variant, main


def test_variant_is_a_label_and_its_overrides():
    assert _parse_variant("shepard=density.correction=shepard,density.every=20") == \
        ("shepard", ["density.correction=shepard", "density.every=20"])


@pytest.mark.parametrize("bad", ["paei", "=density.correction=paei", "paei="])
def test_malformed_variant_is_a_clear_error(bad):
    with pytest.raises(SystemExit, match="expected LABEL=SECTION.KEY=VALUE"):
        _parse_variant(bad)


@pytest.mark.parametrize("argv, words", [(["--repeat", "0"], "--repeat 0: expected at least 1"),
                                         (["--ranks", "2", "0"], "--ranks 0: expected at least 1"),
                                         (["--steps", "-1"], "--steps -1: expected at least 1"),
                                         (["--dx", "nan"], "--dx nan: expected a positive spacing")])
def test_bad_counts_are_usage_errors_before_any_run(capsys, argv, words):
    """Refused up front (--repeat 0 once crashed after the compile run)."""
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2 and words in capsys.readouterr().err


@pytest.mark.parametrize("argv, words", [
    (["--dx", "0.03"], "numerics.dx = 0.03 does not divide tank.water_width"),
    (["--set", "numerics.dxx=1"], "unknown key numerics.dxx"),
    (["--variant", "a=numerics.kernel=foo"], "numerics.kernel = 'foo': allowed values")])
def test_a_bad_config_is_one_line_and_exit_2_before_any_run(capsys, argv, words):
    """As in python -m psph; it was a ConfigError traceback from the worker
    under mpirun, after the table's header."""
    with pytest.raises(SystemExit) as stop:
        main(argv + ["--steps", "5", "--ranks", "1"])
    captured = capsys.readouterr()
    assert stop.value.code == 2 and captured.out == ""
    assert captured.err.startswith("psph.bench: error: ") and words in captured.err
    assert len(captured.err.splitlines()) == 1


def test_a_run_the_worker_refuses_is_its_one_line(capsys, monkeypatch):
    """A refusal only the run can make (too many ranks for the strips) comes
    from the worker under mpirun: the launcher passes on its one line and
    exit code, not mpirun's whole output."""
    import subprocess

    import psph.bench as bench

    line = f"{bench.WORKER_ERROR}40 ranks is too many for this domain: ... at most 8 rank(s)"
    done = subprocess.CompletedProcess([], 2, stdout="", stderr=f"{line}\n---\nmpirun noise\n")
    monkeypatch.setattr(bench.subprocess, "run", lambda *a, **k: done)
    with pytest.raises(SystemExit) as stop:
        bench._launch(40, 0.0365, 5, "/nonexistent", [])
    assert stop.value.code == 2 and capsys.readouterr().err == line + "\n"


def test_a_refused_benchmark_run_leaves_no_output_folder(tmp_path, monkeypatch, comm):
    """run_dam_break's temporary folder goes also when the run is refused."""
    import psph.bench as bench
    import psph.runner
    from psph.errors import DecompositionError

    monkeypatch.setattr(bench.tempfile, "tempdir", str(tmp_path))

    def refuse(*args, **kwargs):
        raise DecompositionError("too many ranks")

    monkeypatch.setattr(psph.runner, "run_case", refuse)
    with pytest.raises(DecompositionError):
        bench.run_dam_break(comm, 0.0365, 5)
    assert list(tmp_path.iterdir()) == []


def test_the_boundary_benchmark_refuses_a_bad_dx_before_any_run(capsys):
    from psph.bench_boundary import main as boundary_main

    with pytest.raises(SystemExit) as stop:
        boundary_main(["--dx", "0.03"])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.startswith("psph.bench_boundary: error: numerics.dx = 0.03")


def test_boundary_cost_fit_recovers_known_costs():
    """The boundary-weight fit is plain least squares: step times built from
    known per-particle costs give those costs back (to round-off), and zero
    standard errors; noise gives errors of its size."""
    import numpy as np

    from psph.bench_boundary import fit_costs
    rng = np.random.default_rng(1)
    counts = rng.integers(500, 20000, size=(12, 2))
    exact = (5e-5, 3.1e-7, 2.9e-7)
    rows = [(int(f), int(b), exact[0] + exact[1] * f + exact[2] * b) for f, b in counts]
    coef, err = fit_costs(rows)
    np.testing.assert_allclose(coef, exact, rtol=1e-9)
    assert np.all(err < 1e-9 * np.abs(coef))
    noisy = [(f, b, t * (1.0 + 0.01 * rng.standard_normal())) for f, b, t in rows]
    coef, err = fit_costs(noisy)
    assert np.all(np.abs(coef - exact) < 5 * err)


def test_boundary_cost_tanks_have_the_requested_water():
    """The timed tanks hold width x depth of water at dx (one particle per dx^2)."""
    import numpy as np

    from psph import cases
    from psph.bench_boundary import tank_config
    from psph.physics.fluid import FLUID
    cfg = tank_config(0.01, 0.06, 0.5)
    setup = cases.get(cfg.case).build(cfg)
    n_fluid = int(np.count_nonzero(setup.particles.kind == FLUID))
    assert n_fluid == round(0.06 * 0.5 / 0.01 ** 2)
    assert cfg.tank.height == pytest.approx(0.6)


def test_sync_loss_splits_into_fixed_difference_and_turns():
    """bench_sync's decomposition: a rank always 1 ms slower loses exactly
    its difference (all fixed); ranks taking turns lose as much with no
    fixed part."""
    import re

    from psph.bench_sync import _SKIP, report

    def numbers(text):
        line = text.splitlines()[-1]
        return [float(v) for v in re.findall(r"([0-9.]+) s", line)]

    pad = [0.0] * _SKIP
    steady = report([pad + [0.011] * 100, pad + [0.010] * 100])
    assert numbers(steady) == pytest.approx([0.05, 0.05, 0.0], abs=1e-12)
    turns = report([pad + [0.011, 0.010] * 50, pad + [0.010, 0.011] * 50])
    assert numbers(turns) == pytest.approx([0.05, 0.0, 0.05], abs=1e-12)


def _record(loop_s, n=1000, steps=10, comm_s=0.0, compile_s=0.0, rss_mib=(100.0,)):
    """A worker's BENCH record (psph.bench._worker) with these figures."""
    return {"ranks": len(rss_mib), "n": n, "steps": steps, "loop_s": loop_s, "compile_s": compile_s,
            "comm_s": comm_s, "rss_mib": list(rss_mib)}


def _row(text, ranks):
    """The numbers of the table row of ``ranks`` ("2.00 [1.00]" as two numbers)."""
    for line in text.splitlines():
        fields = line.replace("[", " ").replace("]", " ").split()
        if fields and fields[0] == str(ranks):
            return [float(v) for v in fields]
    raise AssertionError(f"no row for {ranks} rank(s) in\n{text}")


def test_rank_table_reports_the_median_run_and_the_ceiling_by_their_definitions(capsys, monkeypatch):
    """bench's table from synthetic worker records (no run): each rank
    count's figures come from its median cached run (the fastest in
    brackets), us per particle-step = loop / (n steps) 1e6, core-us = that
    x ranks, speed-up = t_1 / t_r, efficiency = speed-up / ranks, comm % =
    100 comm_s / loop, MiB/rank the largest rank's, B/part = MiB 2^20
    ranks / n, compile s from the cold run; the ceiling is 2 t_alone /
    t_pair (t_pair: the median over the pairs of the slower run of each)
    and the 2-rank speed-up is given as a share of it.  Every record of a
    rank count differs in each figure, so a row built from another record
    than the median one shows."""
    import argparse

    import psph.bench as bench

    warm = {1: [_record(3.0, comm_s=0.3, compile_s=0.6, rss_mib=[300.0]),
                _record(1.0, comm_s=0.1, compile_s=0.4, rss_mib=[100.0]),
                _record(2.0, comm_s=0.5, compile_s=0.5, rss_mib=[200.0])],  # the median
            2: [_record(1.5, comm_s=0.3, compile_s=0.7, rss_mib=[150.0, 140.0]),
                _record(0.5, comm_s=0.1, compile_s=0.6, rss_mib=[50.0, 40.0]),
                _record(1.0, comm_s=0.25, compile_s=0.8, rss_mib=[80.0, 100.0])]}  # the median
    cold = {1: _record(2.2, compile_s=9.0), 2: _record(1.2, compile_s=11.0, rss_mib=[1.0, 1.0])}
    calls = {1: 0, 2: 0}

    def launch(ranks, dx, steps, cache, overrides):
        k = calls[ranks]
        calls[ranks] += 1
        return cold[ranks] if k == 0 else warm[ranks][k - 1]

    pairs = iter([[_record(2.5), _record(2.2)], [_record(1.0), _record(3.0)],
                  [_record(2.4), _record(2.3)]])  # the slower of each: 2.5, 3.0, 2.4; median 2.5
    monkeypatch.setattr(bench, "_launch", launch)
    monkeypatch.setattr(bench, "_launch_pair", lambda *args: next(pairs))
    bench._compare_rank_counts(argparse.Namespace(dx=0.01, steps=10, ranks=[1, 2], repeat=3,
                                                  ceiling=True, set=[]))
    out = capsys.readouterr().out
    particle_steps = 1000 * 10
    us1, us2 = 2.0 / particle_steps * 1e6, 1.0 / particle_steps * 1e6
    assert _row(out, 1) == pytest.approx([1, 1000, 10, 2.0, 1.0, us1, us1, 1.0, 1.0, 25.0, 200.0,
                                          200.0 * 2**20 / 1000, 9.0, 0.5], rel=1e-3, abs=5e-3)
    assert _row(out, 2) == pytest.approx([2, 1000, 10, 1.0, 0.5, us2, 2 * us2, 2.0, 1.0, 25.0, 100.0,
                                          100.0 * 2**20 * 2 / 1000, 11.0, 0.8], rel=1e-3, abs=5e-3)
    ceiling = 2 * 2.0 / 2.5
    assert f"take 2.50 s (the slower of the two, median) against 2.00 s alone: at most " \
           f"{ceiling:.2f}x on 2 cores" in out
    assert f"the 2-rank speed-up 2.00x is {2.0 / ceiling:.0%} of that ceiling" in out


def test_variant_comparison_is_each_fastest_run_against_the_first_variants_fastest(
        capsys, monkeypatch, tmp_path):
    """bench --variant from synthetic worker records (no run): a variant's
    us per particle-step is its fastest run's loop / (n steps) 1e6, with
    its median run's beside it, and its relative cost is its fastest run
    over the first variant's fastest (the machine's noise only ever slows a
    run down); --json holds the same figures and every loop time."""
    import argparse
    import json

    import psph.bench as bench

    loops = {"a": [3.0, 1.0, 2.0], "b": [1.5, 0.5, 4.0]}  # fastest 1.0 and 0.5, medians 2.0 and 1.5
    calls = {"a": 0, "b": 0}

    def launch(ranks, dx, steps, cache, overrides):
        label = "a" if "density.every=10" in overrides else "b"
        k = calls[label]
        calls[label] += 1
        return _record(9.9 if k == 0 else loops[label][k - 1], n=2000, steps=5)  # first: compile

    monkeypatch.setattr(bench, "_launch", launch)
    json_path = tmp_path / "variants.json"
    bench._compare_variants(argparse.Namespace(dx=0.01, steps=5, repeat=3, set=[], json=str(json_path)),
                            {"a": ["density.every=10"], "b": ["density.every=20"]})
    out = capsys.readouterr().out
    per = 1e6 / (2000 * 5)
    results = json.loads(json_path.read_text())
    for label, fast, mid, relative in (("a", 1.0, 2.0, 1.0), ("b", 0.5, 1.5, 0.5)):
        got = results[label]
        assert got["us_per_particle_step"] == pytest.approx(fast * per)
        assert got["median_us_per_particle_step"] == pytest.approx(mid * per)
        assert got["relative"] == pytest.approx(relative)
        assert got["all_loop_s"] == loops[label] and (got["n"], got["steps"]) == (2000, 5)
        line = f"{label:>12}     2000 particles  {fast * per:7.3f} us/p-step (median {mid * per:.3f})" \
               f"  x{relative:5.2f}"
        assert line in out.splitlines(), out


def test_boundary_cost_standard_errors_are_the_least_squares_ones():
    """fit_costs' standard errors are sqrt(diag(s^2 (A^T A)^-1)) with s^2 =
    RSS / (n - 3), n rows less the 3 fitted costs.  On the 2 x 2 design
    (N_fluid, N_boundary) in {0, 1}^2 the residual of the step times
    t = c + d (1, -1, -1, 1) is exactly d (1, -1, -1, 1) (that vector is
    orthogonal to the columns of A), so RSS = 4 d^2 and s^2 = 4 d^2 / 1;
    (A^T A)^-1 = [[3, -2, -2], [-2, 4, 0], [-2, 0, 4]] / 4 by hand, so the
    errors are (sqrt(3), 2, 2) |d|."""
    import numpy as np

    from psph.bench_boundary import fit_costs

    c, d = (5e-5, 3e-7, 6e-7), 1e-6
    design = [(0, 0, 1.0), (1, 0, -1.0), (0, 1, -1.0), (1, 1, 1.0)]
    rows = [(nf, nb, c[0] + c[1] * nf + c[2] * nb + d * sign) for nf, nb, sign in design]
    coef, err = fit_costs(rows)
    np.testing.assert_allclose(coef, c, rtol=1e-6)
    np.testing.assert_allclose(err, [np.sqrt(3.0) * d, 2 * d, 2 * d], rtol=1e-6)


def test_boundary_benchmark_reports_the_boundary_cost_over_the_fluid_cost(capsys, monkeypatch):
    """bench_boundary's result from step times made of known per-particle
    costs (no run): boundary_weight = c_boundary / c_fluid."""
    import psph.bench_boundary as bench_boundary
    import psph.runner

    c_step, c_fluid, c_boundary = 5e-5, 3e-7, 6e-7

    def time_steps(cfg, steps):
        t = cfg.tank
        n_fluid = round(t.water_width * t.water_depth / cfg.numerics.dx ** 2)
        n_boundary = round((t.width + 2 * t.height) * 3 / cfg.numerics.dx)  # about 3 wall layers
        return n_fluid, n_boundary, c_step + c_fluid * n_fluid + c_boundary * n_boundary

    monkeypatch.setattr(bench_boundary, "time_steps", time_steps)
    monkeypatch.setattr(psph.runner, "warm_up", lambda comm: 0.0)
    bench_boundary.main(["--rounds", "1"])
    out = capsys.readouterr().out
    assert f"boundary_weight = {c_boundary / c_fluid:.2f} +- 0.00; configured default:" in out, out
    assert f"fluid {c_fluid * 1e9:.1f} +- 0.0 ns, boundary {c_boundary * 1e9:.1f} +- 0.0 ns" in out, out


def test_sync_report_leaves_out_the_first_calls_and_counts_ties_for_rank_0():
    """bench_sync leaves out each rank's first _SKIP calls (initialisation,
    first touch of memory): here rank 0's are far slower than rank 1's, and
    they change none of the figures.  "slowest rank per call: rank 0 in K"
    counts the calls where rank 0's time is the largest (>=: ties count for
    it): every call when it is always 1 ms slower, every other call when
    the ranks take turns, and every call when both take the same time."""
    import re

    from psph.bench_sync import _SKIP, report

    def numbers(text):
        line = text.splitlines()[-1]
        return [float(v) for v in re.findall(r"([0-9.]+) s", line)]

    slow, fast = [1.0] * _SKIP, [0.001] * _SKIP  # rank 0's first calls, rank 1's
    steady = report([slow + [0.011] * 100, fast + [0.010] * 100])
    assert numbers(steady) == pytest.approx([0.05, 0.05, 0.0], abs=1e-12)
    assert "slowest rank per call: rank 0 in 100 of 100" in steady
    assert "rank 0: fluid pass 1.100 s over 100 calls" in steady
    turns = report([slow + [0.011, 0.010] * 50, fast + [0.010, 0.011] * 50])
    assert numbers(turns) == pytest.approx([0.05, 0.0, 0.05], abs=1e-12)
    assert "slowest rank per call: rank 0 in 50 of 100" in turns
    tied = report([slow + [0.010] * 100, fast + [0.010] * 100])
    assert "slowest rank per call: rank 0 in 100 of 100" in tied
    assert numbers(tied) == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
