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
