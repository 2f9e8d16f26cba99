#!/usr/bin/env python3
"""Mutation sweep: do the tests catch real bugs?

    .venv/bin/python run/mutation_sweep.py [NAME ...]     # all, or the named mutants

Clones the committed HEAD into a temporary folder and, for each mutant
below (a small, plausible bug: one exact text replacement), applies it,
runs the tests that should catch it with ``pytest -x`` and restores the
file, after checking that the unmutated code passes those tests.  A
mutant is *killed* when pytest reports failing tests (exit code
1); any other outcome (passing, or the mutant breaking the import) is
reported as such.  Exit code 0 when every mutant was killed, 1 otherwise.
Uncommitted changes are not part of the sweep.  About 13 minutes on the
2-core machine (numba recompiles each mutated kernel file; the one-rank
SIGTERM mutant takes its test's 120 s hang timeout).

A mutant whose text no longer occurs exactly once in the code (the code
changed) is reported as "stale" and counts as not killed: update it.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# name: (file, old text, new text, tests that should catch it)
MUTANTS = {
    "wendland_constant_1pc": (
        "psph/physics/kernels.py",
        "return 7.0 / (4.0 * math.pi * h * h) * t * t * t * t * (2.0 * q + 1.0)",
        "return 7.07 / (4.0 * math.pi * h * h) * t * t * t * t * (2.0 * q + 1.0)",
        ["tests/test_kernels.py"]),
    "cubic_gradient_sign": (
        "psph/physics/kernels.py",
        "return 10.0 / (7.0 * math.pi * h * h * h * h) * (-3.0 + 2.25 * q)",
        "return -10.0 / (7.0 * math.pi * h * h * h * h) * (-3.0 + 2.25 * q)",
        ["tests/test_kernels.py"]),
    "eos_exponent_6": (
        "psph/physics/fluid.py", "rg = r2 * r2 * r2 * r\n", "rg = r2 * r2 * r2\n",
        ["tests/test_fluid.py"]),
    "viscosity_on_receding_pairs": (
        "psph/physics/fluid.py", "pab -= av * min(vr, 0.0) * invd * rr", "pab -= av * vr * invd * rr",
        ["tests/test_fluid.py"]),
    "half_laminar_viscosity": (
        "psph/physics/fluid.py", "lam = nu * rs * rs * xgw * invd", "lam = 0.5 * nu * rs * rs * xgw * invd",
        ["tests/test_fluid.py"]),
    "no_vertical_gravity": (
        "psph/physics/fluid.py", "ay[k] = acc[i, 1] + gy", "ay[k] = acc[i, 1]",
        ["tests/test_fluid.py"]),
    "paei_shape_function": (
        "psph/physics/density.py",
        "_SIGN_R = np.array([-1.0, 1.0, 1.0, -1.0])", "_SIGN_R = np.array([-1.0, 1.0, -1.0, -1.0])",
        ["tests/test_density.py"]),
    "paei_without_itself": (
        "psph/physics/density.py",
        "            if kind[k] != FLUID and not use_boundary:\n                continue\n",
        "            if kind[k] != FLUID and not use_boundary:\n                continue\n"
        "            if k == i:\n                continue\n",
        ["tests/test_density.py"]),
    "paei_linear_fit_without_the_offset": (
        "psph/physics/density.py",
        "        return d_bar - b * r_bar - c * s_bar\n", "        return d_bar\n",
        ["tests/test_density.py"]),
    "paei_linear_fit_unclipped": (
        "psph/physics/density.py",
        "return rho_i + min(max(value, d_lo), d_hi)", "return rho_i + value",
        ["tests/test_density.py"]),
    "paei_linear_fit_without_the_upper_clip": (
        "psph/physics/density.py",
        "return rho_i + min(max(value, d_lo), d_hi)", "return rho_i + max(value, d_lo)",
        ["tests/test_density.py"]),
    "paei_linear_fit_without_the_collinear_guard": (
        "psph/physics/density.py",
        "if c_rr > 0.0 and c_ss > 0.0 and det > COLLINEAR * c_rr * c_ss:", "if c_rr > 0.0 and c_ss > 0.0:",
        ["tests/test_density.py"]),
    "paei_linear_fit_with_a_too_strict_collinear_guard": (
        "psph/physics/density.py", "COLLINEAR = 1e-8\n", "COLLINEAR = 1e-3\n",
        ["tests/test_density.py"]),
    "paei_linear_fit_averages_collinear_members": (
        "psph/physics/density.py",
        "    return d_bar - (ur * c_rd + us * c_sd) / c_tt * (ur * r_bar + us * s_bar)\n",
        "    return d_bar\n",
        ["tests/test_density.py"]),
    "paei_fit_not_passed": (
        "psph/solver.py", "                   paei_linear=cfg.density.paei_fit == \"linear\",\n", "",
        ["tests/test_density.py"]),
    "paei_boundary_not_passed": (
        "psph/solver.py", "                   paei_boundary=cfg.density.paei_boundary,\n", "",
        ["tests/test_density_physics.py", "tests/test_hydrostatic.py"]),
    "shepard_without_itself": (
        "psph/physics/density.py",
        "                if kind[k] != FLUID:\n                    continue\n                dx = xi - x[k]",
        "                if kind[k] != FLUID or k == i:\n                    continue\n                dx = xi - x[k]",
        ["tests/test_density.py"]),
    "wall_pressure_without_hydrostatic_term": (
        "psph/physics/boundary.py",
        "pw = (spw + (gx - awx[k]) * srx + (gy - awy[k]) * sry) / sw", "pw = spw / sw",
        ["tests/test_boundary.py"]),
    "time_step_half": (
        "psph/physics/integrate.py", "dt = h / (c0 + vmax)", "dt = 0.5 * h / (c0 + vmax)",
        ["tests/test_time_step.py", "tests/test_hydrostatic.py"]),
    "time_step_0.8": (
        "psph/physics/integrate.py", "dt = h / (c0 + vmax)", "dt = 0.8 * h / (c0 + vmax)",
        ["tests/test_hydrostatic.py"]),
    "torque_sign": (
        "psph/solver.py", "terms[sel, 3 * b + 2] = rx * fy[k] - ry * fx[k]",
        "terms[sel, 3 * b + 2] = ry * fx[k] - rx * fy[k]",
        ["tests/test_floating_body.py"]),
    "mass_for_inertia": (
        "psph/physics/body.py", "self.torque / body.inertia", "self.torque / body.mass",
        ["tests/test_floating_body.py"]),
    "halo_one_column_short": (
        "psph/parallel/domain.py",
        'left_end = int(np.searchsorted(cells, 2 * HALO_COLUMNS * ny, side="left"))',
        'left_end = int(np.searchsorted(cells, (2 * HALO_COLUMNS - 1) * ny, side="left"))',
        ["tests/test_rank_independence.py::test_bit_identical_to_one_rank"]),
    "body_load_reduced_by_max": (
        "psph/solver.py", "    sums = dom.comm.exact_sums(terms)\n",
        "    sums = dom.comm.max(np.array([math.fsum(terms[:, j].tolist())"
        " for j in range(terms.shape[1])]))\n",
        ["tests/test_rank_independence.py::test_floating_body_is_rank_independent"]),
    "frames_in_rank_order": (
        "psph/runner.py",
        "    lo, block = redistribute_by_gid(comm, o.gid, rows, n_total)\n"
        "    data = {\"gid\": np.arange(lo, lo + block.shape[0]),",
        "    lo, block = int(sum(comm.allgather(o.n)[:comm.rank])), rows\n"
        "    data = {\"gid\": o.gid.copy(),",
        ["tests/test_rank_independence.py::test_frame_rows_are_in_gid_order"]),
    "cfl_bound_removed": (
        "psph/config_schema.py", "cfl: float = _spec(0.25, gt=0, le=1.0,", "cfl: float = _spec(0.25, gt=0,",
        ["tests/test_config.py"]),
    # 2026-12-20: survivors of a hunt over the parallel, output and restart
    # layers (37 mutants, 16 not killed then), each with a test since
    "stop_flags_not_reduced": (
        "psph/runner.py", "flags = self.comm.max(np.array([float(stop.requested), float(wall_due)]))",
        "flags = np.array([float(stop.requested), float(wall_due)])",
        ["tests/test_signals.py::test_a_stop_signal_to_one_rank_stops_the_whole_job"]),
    "end_record_written_twice": (
        "psph/runner.py", "        if state.step % out.diagnostics_every != 0:\n            self.record(state)\n"
        "        progress(state, force=True)",
        "        if True:\n            self.record(state)\n        progress(state, force=True)",
        ["tests/test_restart.py::test_restart_equals_the_uninterrupted_run"]),
    "checkpoint_clock_not_reset": (
        "psph/runner.py", "        self.schedule.last_checkpoint_wall = self.wall()\n", "",
        ["tests/test_restart.py::test_wall_clock_checkpoints"]),
    "wall_clock_not_restored": (
        "psph/restart.py", "wall_offset=float(attrs[\"wall_seconds\"]),", "wall_offset=0.0,",
        ["tests/test_restart.py::test_restart_equals_the_uninterrupted_run"]),
    "far_moves_refused_on_restart": (
        "psph/parallel/domain.py", "if problem is None and not allow_far and first_far >= 0:",
        "if problem is None and first_far >= 0:",
        ["tests/test_restart.py::test_restart_equals_the_uninterrupted_run"]),
    "last_good_bodies_not_copied": (
        "psph/restart.py", "[dataclasses.replace(b) for b in bodies])", "list(bodies))",
        ["tests/test_blowup.py::test_last_good_state_is_the_state_before_the_failing_step"]),
    "strip_narrower_than_halo": (
        "psph/parallel/strips.py", "        lo = cuts[r - 1] + min_width\n", "        lo = cuts[r - 1] + min_width - 1\n",
        ["tests/test_strips.py"]),
    "segment_row_repeated": (
        "psph/io/hdf5.py", "    kept = old[old[:, 0] < step]", "    kept = old[old[:, 0] <= step]",
        ["tests/test_hdf5.py"]),
    "killed_write_tmp_kept": (
        "psph/io/checkpoint.py", "    for stale in d.glob(\"step_*.h5.tmp\"):\n        stale.unlink()\n", "",
        ["tests/test_restart.py::test_pruning_removes_the_temporary_file_of_a_killed_write"]),
    "xdmf_velocity_from_positions": (
        "psph/io/xdmf.py", 'base + "/v"', 'base + "/x"',
        ["tests/test_rank_independence.py::test_xdmf_sidecar_points_into_the_file"]),
    "bodies_columns_unchecked": (
        "psph/io/checkpoint.py", 'if len(f["bodies"].shape) != 2 or f["bodies"].shape[1] != 9:', "if False:",
        ["tests/test_restart.py::test_checkpoint_with_damaged_contents_is_one_clean_error"]),
    "stop_signals_not_ignored_after": (
        "psph/stop.py", "            if self._ignore_after:", "            if False:",
        ["tests/test_signals.py::test_the_stop_handlers_leave_as_asked"]),
    # 2026-12-20: survivors of a hunt over the physics layer (61 mutants, 12
    # real gaps then), each with a test since
    "drift_with_the_old_velocity": (
        "psph/physics/integrate.py", "y1[k] = y[k] + dt * vyk", "y1[k] = y[k] + dt * vy[k]",
        ["tests/test_integrate.py"]),
    "second_kick_without_density": (
        "psph/physics/integrate.py", "        rho[k] += half * drho[k]\n        v2 = vx[k]", "        v2 = vx[k]",
        ["tests/test_integrate.py"]),
    "largest_acceleration_not_returned": (
        "psph/physics/fluid.py", "    return amax2\n\n\n@njit", "    return 0.0\n\n\n@njit",
        ["tests/test_fluid.py::test_rates_equal_the_formulas"]),
    "delta_between_fluid_and_walls": (
        "psph/physics/fluid.py", "if dcoef > 0.0 and ka == FLUID and kb == FLUID:", "if dcoef > 0.0:",
        ["tests/test_fluid.py::test_wall_velocity_in_the_viscous_terms_equals_the_formulas"]),
    "eos_gamma_always_7": (
        "psph/physics/fluid.py", "rg = r ** gamma", "rg = r ** 7.0",
        ["tests/test_fluid.py::test_eos_is_tait_for_any_gamma"]),
    "wall_pressure_with_rho0": (
        "psph/physics/boundary.py", "sry += rho[j] * dy * w", "sry += rho0 * dy * w",
        ["tests/test_boundary.py::test_wall_pressure_equals_eq27_by_brute_force"]),
    "wall_kernel_always_wendland": (
        "psph/physics/boundary.py", "w = kernel_w(math.sqrt(r2), h, kernel)", "w = kernel_w(math.sqrt(r2), h, 0)",
        ["tests/test_boundary.py::test_wall_pressure_equals_eq27_by_brute_force"]),
    "dry_wall_keeps_its_density": (
        "psph/physics/boundary.py", "            p[i] = 0.0\n            rho[i] = rho0\n", "            p[i] = 0.0\n",
        ["tests/test_boundary.py::test_wall_pressure_equals_eq27_by_brute_force"]),
    "body_kernel_always_wendland": (
        "psph/physics/body.py", "f = kernel_dwdr_over_r(math.sqrt(r2), h, kernel)",
        "f = kernel_dwdr_over_r(math.sqrt(r2), h, 0)",
        ["tests/test_body.py::test_the_body_takes_the_reaction_of_the_fluid"]),
    "body_body_pairs_loaded": (
        "psph/physics/body.py", "                if kind[i] != FLUID:\n                    continue\n"
        "                dx = x[i] - x[j]",
        "                if kind[i] == 1:\n                    continue\n                dx = x[i] - x[j]",
        ["tests/test_body.py::test_body_particles_take_load_from_the_fluid_only"]),
    "guard_blind_to_a_nan_rate": (
        "psph/physics/guard.py", "\n                and math.isfinite(ay[i]) and math.isfinite(drho[i])):",
        "\n                and math.isfinite(ay[i])):",
        ["tests/test_blowup.py::test_guard_kernel_names_the_first_unsound_particle"]),
    # what the cases build, and the figures the postproc scripts report
    "body_gids_from_zero": (
        "psph/cases/geometry.py", "gid=np.arange(first_gid, first_gid + n)", "gid=np.arange(n)",
        ["tests/test_geometry.py::test_built_gids_are_dense_and_unique"]),
    "initial_density_for_gamma_7": (
        "psph/cases/geometry.py", "exponent = 1.0 / f.gamma", "exponent = 1.0 / 7.0",
        ["tests/test_geometry.py::test_the_initial_pressure_is_the_exact_hydrostatic_one"]),
    "hydrostatic_water_fills_the_tank": (
        "psph/cases/hydrostatic.py", "(0.0, cfg.tank.water_width)", "(0.0, cfg.tank.width)",
        ["tests/test_geometry.py::test_the_hydrostatic_water_block_has_the_configured_width"]),
    "front_deviation_signed": (
        "postproc/dam_break.py", "dev = np.abs(np.interp(rt[keep], T, X) - rx[keep])",
        "dev = np.interp(rt[keep], T, X) - rx[keep]",
        ["tests/test_postproc_figures.py::test_max_deviation_of_a_lagging_front"]),
    "hydrostatic_error_not_over_H": (
        "postproc/hydrostatic.py", "e = (p - rho0 * g * (H - y)) / (rho0 * g * H)",
        "e = (p - rho0 * g * (H - y)) / (rho0 * g)",
        ["tests/test_postproc_figures.py::test_hydrostatic_error_norms"]),
    "study_table_columns_swapped": (
        "postproc/floating_body_study.py", "| {errors(at10)} | {errors(end)} |",
        "| {errors(end)} | {errors(at10)} |",
        ["tests/test_postproc_figures.py::test_floating_body_study_table"]),
    # the time loop's diagnostics, the guard's parameters, the memory check, the benchmarks
    "potential_energy_sign": (
        "psph/runner.py", "m * (-prm.gy) * o.y[f]", "m * prm.gy * o.y[f]",
        ["tests/test_hydrostatic.py::test_energy_diagnostics_are_those_of_the_frames_fluid"]),
    "density_floor_not_scaled_by_rho0": (
        "psph/solver.py", "rho_band=(g.density_min * f.rho0,", "rho_band=(g.density_min,",
        ["tests/test_blowup.py::test_injected_blowup_stops_both_ranks"]),
    "right_wall_face_off": (
        "psph/solver.py", "walls=(0.0, cfg.tank.width, 0.0)", "walls=(0.0, cfg.tank.width + cfg.numerics.dx, 0.0)",
        ["tests/test_blowup.py::test_a_floating_body_that_reaches_the_right_wall_is_a_blowup"]),
    "dt_floor_without_cfl": (
        "psph/solver.py", "dt_floor=g.dt_min_fraction * cfg.numerics.cfl * cfg.h / c0,",
        "dt_floor=g.dt_min_fraction * cfg.h / c0,",
        ["tests/test_blowup.py::test_still_water_stays_above_the_largest_dt_floor"]),
    "memory_limit_the_larger": (
        "psph/memory.py", "    return min(limits) if limits else None", "    return max(limits) if limits else None",
        ["tests/test_memory.py::test_the_memory_available_is_the_smaller_of_the_ram_and_the_cgroup_limit"]),
    "bench_ceiling_without_2": (
        "psph/bench.py", "    ceiling = 2 * t_alone / t_pair", "    ceiling = t_alone / t_pair",
        ["tests/test_bench.py::test_rank_table_reports_the_median_run_and_the_ceiling_by_their_definitions"]),
    # config validation and layering, restart refusals, the CLI, the folder lock
    "density_every_zero_allowed": (
        "psph/config_schema.py", 'every: int = _spec(10, ge=1, doc="steps between corrections',
        'every: int = _spec(10, doc="steps between corrections',
        ["tests/test_config.py::test_bad_values_name_key_and_allowed"]),
    "option_of_zero_ignored": (
        "psph/cli_config.py", "    for (section, key), value in options.items():\n        if value is not None:",
        "    for (section, key), value in options.items():\n        if value:",
        ["tests/test_config.py::test_an_option_of_zero_overrides_the_lower_layers"]),
    "restart_may_change_the_frame_interval": (
        "psph/cli_config.py", '"output": ("checkpoint_every", "checkpoint_seconds", "checkpoint_keep"),',
        '"output": ("interval", "checkpoint_every", "checkpoint_seconds", "checkpoint_keep"),',
        ["tests/test_restart.py::test_bad_restart_is_one_clean_error"]),
    "default_out_without_the_case": (
        "psph/__main__.py", '    return Path("out") / case', '    return Path("out")',
        ["tests/test_config.py::test_without_out_a_run_writes_into_out_slash_its_case"]),
    "quiet_prints_the_done_line": (
        "psph/__main__.py", "    if not args.quiet:\n        # the cost of the steps this process ran",
        "    if True:\n        # the cost of the steps this process ran",
        ["tests/test_config.py::test_quiet_prints_nothing_on_stdout"]),
    "done_line_cost_over_all_steps": (
        "psph/__main__.py", "max(1, summary.steps_run * summary.n_particles)",
        "max(1, summary.steps * summary.n_particles)",
        ["tests/test_config.py::test_after_a_restart_the_done_line_counts_only_the_steps_run_since"]),
    "interrupt_exit_1": (
        "psph/__main__.py", '        sys.stderr.write("psph: interrupted\\n")\n        return 130',
        '        sys.stderr.write("psph: interrupted\\n")\n        return 1',
        ["tests/test_signals.py::test_an_interrupt_of_a_serial_run_exits_130"]),
    "revision_unknown_without_why": (
        "psph/provenance.py", '        return f"unknown ({why})"', '        return "unknown"',
        ["tests/test_provenance.py::test_a_checkout_git_cannot_read_is_unknown_with_git_s_reason"]),
    "lock_kept_on_refusal": (
        "psph/folders.py", "    except BaseException:\n        if lock is not None:\n            lock.close()\n        raise",
        "    except BaseException:\n        raise",
        ["tests/test_folder_lock.py::test_a_refused_folder_is_left_unlocked"]),
    "study_failure_not_recorded": (
        "run/study_lib.sh", '    *) echo "$label (exit $rc)" >> "$study/.failed"\n', "    *)\n",
        ["tests/test_run_scripts.py::test_a_failed_study_run_ends_the_study_before_its_document"]),
    "study_keeps_an_earlier_result": (
        "run/study_lib.sh", '  rm -rf "${study:?}/$label"\n', '  rm -rf "${study:?}/$label/checkpoints"\n',
        ["tests/test_run_scripts.py::test_a_failed_study_run_ends_the_study_before_its_document"]),
    "study_without_its_stop_trap": (
        "run/study_lib.sh", """  trap 'touch "$study/.stopped"' INT TERM\n""", "",
        ["tests/test_run_scripts.py::test_a_sigterm_to_one_of_two_study_runs_stops_both_and_the_study"]),
    "study_subshell_drops_a_sigterm": (
        "run/study_lib.sh", """  trap 'term=1; [ -z "${run:-}" ] || kill -TERM "$run" 2>/dev/null || true' TERM\n""", "",
        ["tests/test_run_scripts.py::test_a_sigterm_to_one_of_two_study_runs_stops_both_and_the_study"]),
    "study_run_starts_after_a_sigterm": (
        "run/study_lib.sh", """  if [ "$term" -eq 1 ]; then\n    touch "$study/.stopped"\n    return 0\n  fi\n""", "",
        ["tests/test_run_scripts.py::test_a_sigterm_to_a_study_run_before_psph_starts_stops_the_study"]),
    "study_part_without_the_rest": (
        "run/compare_density", '    [ -e "$study/$label/result.h5" ] || absent+=("$label")\n', "",
        ["tests/test_run_scripts.py::test_compare_density_refuses_a_part_of_a_study_whose_other_results_are_absent"]),
    "study_pair_waited_for_whole": (
        "run/compare_density", "then wait -n || true; stop_if_stopped; wait;", "then wait;",
        ["tests/test_run_scripts.py::test_a_sigterm_to_one_of_two_study_runs_stops_both_and_the_study"]),
    "demo_refuses_exact_names_only": (
        "run/demo", '( ${#name} -ge 3 && $opt == "$name"* )', '$opt == "$name"',
        ["tests/test_run_scripts.py::test_demo_refuses_options_that_would_plot_another_run"]),
}


def run_mutant(clone: Path, name: str, env: dict) -> str:
    """Apply one mutant in ``clone``, run its tests, restore; the outcome."""
    file, old, new, tests = MUTANTS[name]
    path = clone / file
    original = path.read_text()
    if original.count(old) != 1:
        return f"stale (the text occurs {original.count(old)} times in {file})"
    path.write_text(original.replace(old, new))
    try:
        res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                              *tests], cwd=clone, env=env, capture_output=True, text=True,
                             timeout=3000)
    finally:
        path.write_text(original)
    failed = [line for line in res.stdout.splitlines() if line.startswith("FAILED")]
    if res.returncode == 1 and failed:
        return "killed by " + failed[0].split(" - ")[0].removeprefix("FAILED ")
    return f"NOT killed (pytest exit {res.returncode}: {res.stdout.strip().splitlines()[-1:]})"


def main(names: list[str]) -> int:
    unknown = [n for n in names if n not in MUTANTS]
    if unknown:
        sys.stderr.write(f"unknown mutant(s) {unknown}; known: {', '.join(MUTANTS)}\n")
        return 2
    selected = names or list(MUTANTS)
    with tempfile.TemporaryDirectory(prefix="psph-mutants-") as tmp:
        clone = Path(tmp) / "psph"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        # the tests' conftest sets the MPI and HDF5 defaults (psph.parallel.environment)
        env = dict(os.environ, PYTHONPATH=str(clone), OMPI_ALLOW_RUN_AS_ROOT="1",
                   OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        targets = sorted({t for n in selected for t in MUTANTS[n][3]})
        base = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                               *targets], cwd=clone, env=env, capture_output=True, text=True)
        if base.returncode != 0:  # a failing test would "kill" every mutant
            sys.stderr.write("the unmutated code fails its tests; no sweep:\n" + base.stdout[-2000:])
            return 1
        print(f"unmutated: {base.stdout.strip().splitlines()[-1]}", flush=True)
        killed = 0
        for name in selected:
            start = time.perf_counter()
            outcome = run_mutant(clone, name, env)
            killed += outcome.startswith("killed")
            print(f"{name:40s} {outcome}  ({time.perf_counter() - start:.0f} s)", flush=True)
    print(f"{killed} of {len(selected)} mutants killed")
    return 0 if killed == len(selected) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
