"""Configuration: every kind of bad input is a ConfigError naming the key
and what is allowed; the CLI turns it into one line on stderr and exit 2."""
import dataclasses
import math
import re
import sys
import tomllib
import typing

import pytest

from psph import cases
from psph.cli_config import config_from_args
from psph.config import MAX_FRAMES, MAX_STEPS, Config, NumericsConfig, _check_value, build_config, merge
from psph.config_text import MAX_CASE_FILE_BYTES, parse_override, to_toml
from psph.errors import ConfigError
from psph.physics.support import VISCOUS_DT_FACTOR
from psph.__main__ import make_parser

from conftest import mpi_env, run_job, run_psph


def cfg_of(*argv):
    return config_from_args(make_parser().parse_args(list(argv)))


def raw(name="dam_break", **sections):
    return merge(merge({"case": name}, cases.get(name).DEFAULTS), sections)


def test_defaults_and_layers():
    cfg = cfg_of("dam_break", "--set", "numerics.cfl=0.2", "--dx", "0.00292", "--end-time", "0.1")
    assert cfg.numerics.cfl == 0.2 and cfg.numerics.dx == 0.00292 and cfg.run.end_time == 0.1
    assert cfg.tank.width == pytest.approx(4 * 0.146)
    # the effective config written out reads back to the same config
    again = build_config(tomllib.loads(to_toml(cfg)), cases.names())
    assert again == cfg


def test_walls_as_deep_as_the_kernel_support_are_accepted():
    for layers in (0, 3, 5):
        build_config(raw(numerics={"wall_layers": layers}), cases.names())
    build_config(raw(numerics={"wall_layers": 4, "h_factor": 1.6}), cases.names())


def test_later_layers_win(tmp_path):
    """The same key in every layer: the dedicated option beats --set, which
    beats the case file, which beats the case's defaults, which beat the
    built-in default; removing the winner each time exposes the next."""
    f = tmp_path / "case.toml"
    f.write_text('case = "dam_break"\n[numerics]\ndx = 0.0073\n[run]\nend_time = 0.3\n')  # a/20
    assert cfg_of(str(f), "--set", "numerics.dx=0.00584", "--dx", "0.00292").numerics.dx == 0.00292
    assert cfg_of(str(f), "--set", "numerics.dx=0.00584").numerics.dx == 0.00584
    assert cfg_of(str(f)).numerics.dx == 0.0073
    assert cfg_of("dam_break").numerics.dx == pytest.approx(0.146 / 40)  # the case's default
    assert cfg_of("dam_break").numerics.cfl == NumericsConfig().cfl  # no case sets it: built-in
    assert cfg_of(str(f), "--set", "run.end_time=0.2", "--end-time", "0.1").run.end_time == 0.1
    assert cfg_of(str(f), "--set", "run.end_time=0.2").run.end_time == 0.2
    assert cfg_of(str(f)).run.end_time == 0.3


def test_bare_string_override():
    assert parse_override("numerics.kernel=cubic") == {"numerics": {"kernel": "cubic"}}
    assert parse_override("numerics.dx=0.01") == {"numerics": {"dx": 0.01}}


@pytest.mark.parametrize("sections, words", [
    ({"numerics": {"dxx": 0.1}}, ["numerics.dxx", "allowed keys", "dx"]),
    ({"nonsense": {"a": 1}}, ["[nonsense]", "allowed sections", "numerics"]),
    ({"numerics": {"dx": "small"}}, ["numerics.dx", "expected a number"]),
    ({"numerics": {"dx": -0.01}}, ["numerics.dx", "must be > 0"]),
    ({"numerics": {"dx": float("nan")}}, ["numerics.dx", "finite"]),
    ({"numerics": {"kernel": "gauss"}}, ["numerics.kernel", "'wendland'", "'cubic'"]),
    ({"output": {"diagnostics_every": 2.5}}, ["output.diagnostics_every", "integer"]),
    ({"density": {"paei_boundary": 1}}, ["density.paei_boundary", "true or false"]),
    ({"density": {"paei_fit": "quadratic"}}, ["density.paei_fit", "'average'", "'linear'"]),
    ({"run": {"max_steps": True}}, ["run.max_steps", "integer"]),
    ({"tank": {"water_width": 9.0}}, ["tank.water_width", "tank.width"]),
    ({"numerics": {"dx": 0.2}}, ["numerics.dx", "too coarse"]),
    ({"fluid": 3}, ["[fluid]", "table"]),
    ({"output": {"interval": 1e-300}}, ["output.interval", "at most 100000"]),
    ({"guard": {"density_min": 1.0, "density_max": 1.0}}, ["guard.density_min", "guard.density_max"]),
    ({"guard": {"density_min": 1.2}}, ["guard.density_min", "must be <= 1.0"]),
    ({"output": {"checkpoint_keep": 0}}, ["output.checkpoint_keep", "must be >= 1"]),
    ({"output": {"checkpoint_seconds": -5}}, ["output.checkpoint_seconds", "must be >= 0"]),
    # the run takes the step count modulo these: 0 was a ZeroDivisionError in the first step
    ({"density": {"every": 0}}, ["density.every = 0", "must be >= 1"]),
    ({"output": {"diagnostics_every": 0}}, ["output.diagnostics_every = 0", "must be >= 1"]),
    # a fraction of imbalance: at 0 (or below) any imbalance at all would rebalance the strips
    ({"parallel": {"rebalance_threshold": 0.0}}, ["parallel.rebalance_threshold = 0.0", "must be > 0"]),
    ({"fluid": {"rho0": 1e-160}}, ["fluid.rho0 = 1e-160", "rho0^2", "double precision"]),
    # rho0^2 is normal, but the viscous terms' (r^2 + (0.1 h)^2) rho_a rho_b (rho_a + rho_b) is 0
    ({"fluid": {"rho0": 1e-110}}, ["fluid.rho0 = 1e-110 give 0.02 h^2 rho0^3 = 0", "double precision"]),
    ({"fluid": {"rho0": 1e150}}, ["fluid.rho0 = 1e+150 give 0.02 h^2 rho0^3 = inf"]),
    # the column a = 0.146 m is 29.2 spacings of 5 mm: the block overfilled (or fell short of) it
    ({"numerics": {"dx": 0.005}}, ["numerics.dx = 0.005 does not divide tank.water_width = 0.146",
                                   "29.2000 spacings", "e.g. dx = 0.00486667 or 0.00503448"]),
    ({"fluid": {"gravity": 0.0}}, ["fluid.gravity = 0", "give fluid.c0"]),
    # Tait at the bottom of the 2a column: (1 + 7 g H / c0^2)^(1/7) = 1.3146 at c0 = 1.1 sqrt(g H)
    ({"fluid": {"c0_factor": 1.1}}, ["density at the bottom, 1.3146 rho0", "guard.density_max = 1.3"]),
    ({"guard": {"density_max": 1.0}}, ["density at the bottom, 1.00", "guard.density_max = 1:"]),
    # linear Tait (gamma = 1, B = c0^2 rho0): 1 + g H / c0^2 = 1 + 1/c0_factor^2 = 1.44444 at
    # c0_factor 1.5, whatever the depth (the exponent 1/gamma, not 1/7, decides it)
    ({"fluid": {"gamma": 1.0, "c0_factor": 1.5}}, ["density at the bottom, 1.44444 rho0",
                                                   "guard.density_max = 1.3"]),
    ({"tank": {"width": 1e-90, "height": 1e-90, "water_width": 1e-90, "water_depth": 1e-90},
      "numerics": {"dx": 2e-91}}, ["numerics.dx = 2e-91", "h^4"]),
    ({"fluid": {"c0": 0.5}}, ["c0 = 0.5 m/s", "below sqrt(g H)"]),  # dam break: sqrt(g 2a) = 1.69 m/s
    ({"fluid": {"c0_factor": 0.9}}, ["fluid.c0_factor", "below sqrt(g H)"]),
    ({"fluid": {"nu": 1e6}}, ["fluid.nu = 1e+06", "viscous time-step limit", "guard.dt_min_fraction"]),
    ({"guard": {"dt_min_fraction": 1.0}}, ["guard.dt_min_fraction", "must be <= 0.5"]),
    # h = 1.5 dx: the support 2h = 3 dx needs 3 layers (and h = 1.6 dx, 3.2 dx, 4)
    ({"numerics": {"wall_layers": 2}}, ["numerics.wall_layers = 2", "at least 3 layers"]),
    ({"numerics": {"wall_layers": 3, "h_factor": 1.6}}, ["numerics.wall_layers = 3", "at least 4"]),
    # a time step of at most cfl h/c0 = 1.4e-33 s: 4e32 steps to end_time
    ({"fluid": {"c0": 1e30}}, ["run.end_time = ", "time steps", "c0 = 1e+30 m/s", "at most 1e+09"]),
    ({"numerics": {"cfl": 1e-300}}, ["numerics.cfl = 1e-300", "time steps"]),
    # h = 1.5 dx: an element of half-width 0.6 h = 0.9 dx holds the particle alone
    ({"density": {"paei_half_width": 0.6}}, ["density.paei_half_width = 0.6", "0.9 dx", "at least 1/h_factor"]),
])
def test_bad_values_name_key_and_allowed(sections, words):
    with pytest.raises(ConfigError) as err:
        build_config(raw(**sections), cases.names())
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize("case, sections, words", [
    ("dam_break", {"body": {"mass": 100.0}},
     ["body.mass = 100.0", "only with case = 'floating_body'", "case = 'dam_break' would ignore it"]),
    ("hydrostatic", {"body": {"fixed": True}}, ["body.fixed = True", "case = 'floating_body'"]),
    ("hydrostatic", {"gate": {"speed": 1.0}}, ["gate.speed = 1.0", "case = 'dam_break'", "'hydrostatic'"]),
    ("floating_body", {"gate": {"speed": 1.0}}, ["gate.speed = 1.0", "case = 'dam_break'"]),
    ("dam_break", {"density": {"delta": 0.2}},
     ["density.delta = 0.2", "density.correction = 'delta'", "density.correction = 'paei' would ignore"]),
    ("dam_break", {"density": {"correction": "delta", "every": 5}},
     ["density.every = 5", "density.correction = 'paei' or 'shepard'"]),
    ("dam_break", {"density": {"correction": "shepard", "paei_half_width": 2.0}},
     ["density.paei_half_width = 2.0", "density.correction = 'paei'", "'shepard' would ignore"]),
    ("hydrostatic", {"density": {"correction": "none", "paei_boundary": False}},
     ["density.paei_boundary = False", "density.correction = 'paei'"]),
    ("hydrostatic", {"density": {"correction": "shepard", "paei_fit": "linear"}},
     ["density.paei_fit = 'linear'", "density.correction = 'paei'", "'shepard' would ignore"]),
    ("hydrostatic", {"fluid": {"c0": 40.0, "c0_factor": 12.0}},
     ["fluid.c0_factor = 12.0", "fluid.c0 = 0.0", "fluid.c0 = 40.0 would ignore"]),
])
def test_setting_the_configuration_would_not_read_is_refused(case, sections, words):
    """A value the run would ignore is an error, not a silent no-op."""
    with pytest.raises(ConfigError) as err:
        build_config(raw(case, **sections), cases.names())
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize("case, section, key, value", [
    ("dam_break", "gate", "speed", 1.0),
    ("floating_body", "body", "mass", 150.0),
    ("dam_break", "body", "mass", 160.0),  # the default, said explicitly
    ("hydrostatic", "gate", "speed", 0.0),
    ("dam_break", "density", "every", 20),  # paei reads it
    ("dam_break", "density", "paei_half_width", 2.0),
    ("hydrostatic", "density", "paei_fit", "linear"),
    ("hydrostatic", "fluid", "c0_factor", 12.0),  # read, as fluid.c0 = 0
])
def test_settings_the_configuration_reads_are_accepted(case, section, key, value):
    cfg = build_config(raw(case, **{section: {key: value}}), cases.names())
    assert getattr(getattr(cfg, section), key) == value


def test_the_effective_config_marks_what_it_does_not_read():
    text = to_toml(cfg_of("dam_break"))  # paei: density.delta unread; [body] unread
    assert [line for line in text.splitlines() if "#" in line] == [
        "delta = 0.1  # read only with density.correction = 'delta'",
        "[body]  # read only with case = 'floating_body'"]
    assert build_config(tomllib.loads(text), cases.names()) == cfg_of("dam_break")


def test_shepard_and_delta_read_their_settings():
    cfg = build_config(raw(density={"correction": "shepard", "every": 20}), cases.names())
    assert cfg.density.every == 20
    cfg = build_config(raw(density={"correction": "delta", "delta": 0.05}), cases.names())
    assert cfg.density.delta == 0.05


def test_unknown_case_names_the_choices():
    with pytest.raises(ConfigError) as err:
        cfg_of("dam_brake")
    assert "dam_brake" in str(err.value) and "hydrostatic" in str(err.value)


def test_case_file(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('case = "hydrostatic"\n[numerics]\ndx = 0.05\n')
    assert cfg_of(str(f)).numerics.dx == 0.05
    f.write_text('[numerics]\ndx = 0.05\n')
    with pytest.raises(ConfigError, match="'case'"):
        cfg_of(str(f))


def test_case_file_size_limit_is_enforced_at_its_bound(tmp_path):
    """A case file of exactly MAX_CASE_FILE_BYTES (a comment fills it up) is
    read; one byte more is refused by size, naming the file and the limit."""
    f = tmp_path / "c.toml"
    head = 'case = "hydrostatic"\n#'
    for size, refused in ((MAX_CASE_FILE_BYTES, False), (MAX_CASE_FILE_BYTES + 1, True)):
        f.write_text(head + "x" * (size - len(head) - 1) + "\n")
        assert f.stat().st_size == size
        if refused:
            with pytest.raises(ConfigError) as err:
                cfg_of(str(f))
            assert str(err.value) == f"case file {f} is larger than {MAX_CASE_FILE_BYTES} bytes"
        else:
            assert cfg_of(str(f)).case == "hydrostatic"


def test_an_option_of_zero_overrides_the_lower_layers(tmp_path):
    """--max-steps 0 means no limit (README) and, like any dedicated option,
    beats the case file and --set: a 0 is a value given, not an option left out."""
    f = tmp_path / "c.toml"
    f.write_text('case = "hydrostatic"\n[run]\nmax_steps = 10\n')
    assert cfg_of(str(f)).run.max_steps == 10  # the control
    assert cfg_of(str(f), "--max-steps", "0").run.max_steps == 0
    assert cfg_of("hydrostatic", "--set", "run.max_steps=10", "--max-steps", "0").run.max_steps == 0


@pytest.mark.parametrize("body, words", [
    ("[numerics]\nkernal = 'cubic'\n", "unknown key numerics.kernal; allowed keys of [numerics]"),
    ("[numerix]\ndx = 0.05\n", "unknown section [numerix]")])
def test_a_misspelt_name_in_a_case_file_names_the_file(tmp_path, body, words):
    """No later layer can mend a misspelt section or key, so the error says
    where it is (the same name in a --set names no file)."""
    f = tmp_path / "c.toml"
    f.write_text('case = "hydrostatic"\n' + body)
    with pytest.raises(ConfigError) as err:
        cfg_of(str(f))
    assert str(err.value).startswith(f"case file {f}: {words}"), err.value


def test_a_later_layer_mends_a_bad_value_of_a_case_file(tmp_path):
    """Later layers win, also over a value the file alone would be refused
    for; a bad value that stays is refused by its key."""
    f = tmp_path / "c.toml"
    f.write_text('case = "hydrostatic"\n[numerics]\ncfl = 2.0\n')
    assert cfg_of(str(f), "--set", "numerics.cfl=0.3").numerics.cfl == 0.3
    with pytest.raises(ConfigError, match=r"^numerics.cfl = 2.0: must be <= 1.0"):
        cfg_of(str(f))


def test_a_set_typo_names_no_file():
    with pytest.raises(ConfigError) as err:
        cfg_of("hydrostatic", "--set", "numerics.kernal=cubic")
    assert str(err.value).startswith("unknown key numerics.kernal")


@pytest.mark.parametrize("argv, words", [
    (["no_such_case"], ["unknown case", "dam_break"]),
    (["dam_break", "--set", "numerics.bogus=1"], ["numerics.bogus", "allowed keys"]),
    (["dam_break", "--set", "numerics.dx=abc"], ["numerics.dx", "expected a number"]),
    (["dam_break", "--dx", "-0.01"], ["numerics.dx", "must be > 0"]),
    # argparse alone would take these for options ("expected one argument")
    (["dam_break", "--dx", "-1e-3"], ["numerics.dx = -0.001", "must be > 0"]),
    (["dam_break", "--end-time", "-inf"], ["run.end_time = -inf", "finite"]),
    # --show-config refuses what the run would: the cases' own geometry rules
    (["floating_body", "--set", "body.x_centre=10", "--show-config"], ["the body [9.6, 10.4]", "inside the tank"]),
    (["dam_break", "--set", "gate.speed=100", "--show-config"], ["gate.speed = 100", "above the domain"]),
    (["dam_break", "--max-steps", "ten"], ["--max-steps", "integer"]),
    (["NOTTOML"], ["not valid TOML"]),
    (["BINARY"], ["not UTF-8"]),
    (["hydrostatic", "--out", "NOTTOML"], ["bad.toml (--out)", "exists and is not a folder"]),
    (["hydrostatic", "--out", "NOTTOML/sub"], ["sub (--out)", "cannot create it"]),
    (["hydrostatic", "--out", "RESDIR"], ["result.h5 is a folder"]),
    (["hydrostatic", "--out", "XMFDIR"], ["result.xmf is a folder"]),  # once found only after the run
    (["hydrostatic", "--out", "CKPTFILE"], ["(--out)", "checkpoints is not a folder"]),
    (["hydrostatic", "--out", ""], ["--out expects a path", "empty"]),
])
def test_cli_bad_input_one_line_exit_2(tmp_path, argv, words):
    (tmp_path / "bad.toml").write_text("this is = = not toml [\n")
    (tmp_path / "bin.toml").write_bytes(b'case = "\xff\xfe"\n')
    (tmp_path / "res" / "result.h5").mkdir(parents=True)
    (tmp_path / "xmf" / "result.xmf").mkdir(parents=True)
    (tmp_path / "ckf").mkdir()
    (tmp_path / "ckf" / "checkpoints").write_text("a file where the checkpoints folder belongs\n")
    argv = [a.replace("NOTTOML", str(tmp_path / "bad.toml")) if a.startswith("NOTTOML") else
            str(tmp_path / "bin.toml") if a == "BINARY" else
            str(tmp_path / "res") if a == "RESDIR" else
            str(tmp_path / "xmf") if a == "XMFDIR" else
            str(tmp_path / "ckf") if a == "CKPTFILE" else a for a in argv]
    res = run_psph(argv, timeout=60)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr
    for w in words:
        assert w in lines[0]


def test_cli_show_config_and_list():
    res = run_psph(["dam_break", "--show-config", "--set", "density.every=3"], timeout=60)
    assert res.returncode == 0, res.stderr
    assert tomllib.loads(res.stdout)["density"]["every"] == 3
    res = run_psph(["--list"], timeout=60)
    assert res.returncode == 0 and "hydrostatic" in res.stdout and "dam_break" in res.stdout


def test_help_is_printed_once_under_mpirun():
    res = run_psph(["--help"], ranks=2, timeout=60)
    assert res.returncode == 0 and res.stdout.count("usage: python -m psph") == 1, res.stdout


def test_version_names_the_source_and_software_once_under_mpirun():
    from psph import __version__
    from psph.provenance import software_versions, source_revision

    res = run_psph(["--version"], ranks=2, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout == f"psph {__version__}, source {source_revision()}; {software_versions()}\n"


def test_without_out_a_run_writes_into_out_slash_its_case(tmp_path):
    """The default output folder is out/CASE in the working folder (--help,
    README), so that two cases run from one folder do not share a result file."""
    res = run_job([sys.executable, "-m", "psph", "hydrostatic", "--max-steps", "1", "--quiet"],
                  timeout=120, env=mpi_env(), cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    assert (tmp_path / "out" / "hydrostatic" / "result.h5").is_file()
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["hydrostatic"]


def test_quiet_prints_nothing_on_stdout(tmp_path):
    """--quiet: no config echo, progress or done line (README: nothing on stdout)."""
    res = run_psph(["hydrostatic", "--max-steps", "2", "--quiet", "--out", str(tmp_path)], timeout=120)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout == ""
    assert (tmp_path / "result.h5").is_file()  # the control: it ran


DONE = re.compile(r"# done: (\d+) steps to t = \S+ s, (\d+) particles, ([0-9.]+) s wall "
                  r"\(([0-9.]+) core-us per particle-step( over the (\d+) steps since the restart)?\)")


def test_the_done_line_counts_core_microseconds_over_every_rank(tmp_path):
    """core-us per particle-step = wall * ranks / (steps * particles) * 1e6:
    the cost in core time, comparable across rank counts (docs/performance.md).
    Checked on the done line's own printed numbers, within their rounding
    (wall to 0.01 s, core-us to 0.001); 200 steps make the wall time (0.14 s
    on the 2-core VM) large against that rounding, so a factor of ranks shows."""
    ranks, steps_asked = 2, 200
    res = run_psph(["hydrostatic", "--max-steps", str(steps_asked), "--out", str(tmp_path)],
                   ranks=ranks, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    m = DONE.search(res.stdout)
    assert m, res.stdout[-3000:]
    steps, n, wall, us = int(m.group(1)), int(m.group(2)), float(m.group(3)), float(m.group(4))
    assert steps == steps_asked
    per_second = ranks / (steps * n) * 1e6  # core-us per second of wall time
    assert abs(us - wall * per_second) <= 0.005 * per_second + 0.0005, m.group(0)


def test_after_a_restart_the_done_line_counts_only_the_steps_run_since(tmp_path):
    """The wall time is this process's, so the cost divides it by the steps
    it ran (200 after a restart at step 100 of 300), not by the run's 300."""
    first = run_psph(["hydrostatic", "--max-steps", "100", "--quiet", "--out", str(tmp_path),
                      "--set", "output.checkpoint_every=50"], timeout=300)
    assert first.returncode == 0, first.stderr[-3000:]
    checkpoint = tmp_path / "checkpoints" / "step_00000100.h5"
    res = run_psph(["--restart", str(checkpoint), "--max-steps", "300"], timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    m = DONE.search(res.stdout)
    assert m and m.group(6) == "200", res.stdout[-3000:]
    steps, n, wall, us = int(m.group(1)), int(m.group(2)), float(m.group(3)), float(m.group(4))
    assert steps == 300
    per_second = 1 / (200 * n) * 1e6  # core-us per second of wall time, one rank
    assert abs(us - wall * per_second) <= 0.005 * per_second + 0.0005, m.group(0)


def _bounded_fields():
    """(section, key, rule, bound, type) of every field with a range rule."""
    hints = typing.get_type_hints(Config)
    for section in dataclasses.fields(Config):
        if section.name == "case":
            continue
        for f in dataclasses.fields(hints[section.name]):
            for rule in ("gt", "ge", "le"):
                if f.metadata.get(rule) is not None:
                    yield section.name, f.name, rule, f.metadata[rule], f.type


def _just_outside(rule, bound, kind):
    """The nearest value the rule refuses: the bound itself for gt, the next
    value below (ge) or above (le) it."""
    if rule == "gt":
        return int(bound) if kind == "int" else float(bound)
    if kind == "int":
        return int(bound) - 1 if rule == "ge" else int(bound) + 1
    return math.nextafter(float(bound), -math.inf if rule == "ge" else math.inf)


@pytest.mark.parametrize("section, key, rule, bound, kind", list(_bounded_fields()),
                         ids=lambda v: str(v))
def test_every_range_rule_refuses_the_nearest_value_outside(section, key, rule, bound, kind):
    """Each bound the config declares is enforced, at the bound itself: the
    nearest refused value gives a ConfigError naming the key and the rule."""
    case = {"body": "floating_body", "gate": "dam_break"}.get(section, "dam_break")
    value = _just_outside(rule, bound, kind)
    with pytest.raises(ConfigError) as err:
        build_config(raw(case, **{section: {key: value}}), cases.names())
    word = {"gt": ">", "ge": ">=", "le": "<="}[rule]
    assert f"{section}.{key}" in str(err.value) and f"must be {word} {bound}" in str(err.value)
    if rule != "gt":  # and the bound itself is allowed (>= and <= are not > and <)
        field = next(f for f in dataclasses.fields(typing.get_type_hints(Config)[section])
                     if f.name == key)
        assert _check_value(f"{section}.{key}", field, bound) == bound


def test_range_rules_cover_the_keys_that_need_one():
    """The generic test above sees the rules that matter (a rule dropped
    from a field would silently shrink it)."""
    rules = {(s, k, r) for s, k, r, _, _ in _bounded_fields()}
    for needed in [("numerics", "cfl", "le"), ("numerics", "cfl", "gt"), ("numerics", "dx", "gt"),
                   ("numerics", "h_factor", "le"), ("numerics", "h_factor", "ge"),
                   ("density", "paei_half_width", "le"), ("parallel", "boundary_weight", "le"),
                   ("output", "checkpoint_keep", "ge"), ("output", "checkpoint_keep", "le"),
                   ("guard", "dt_min_fraction", "le"), ("fluid", "rho0", "gt"),
                   ("body", "mass", "gt"), ("gate", "speed", "ge"),
                   ("density", "every", "ge"), ("output", "diagnostics_every", "ge"),
                   ("parallel", "rebalance_threshold", "gt")]:
        assert needed in rules, needed


@pytest.mark.parametrize("viscous", [False, True], ids=["acoustic limit", "viscous limit"])
def test_step_count_limit_is_enforced_at_its_bound(viscous):
    """run.end_time / (cfl min(h/c0, h^2/(2 nu))) steps at least: refused just
    above MAX_STEPS, accepted just below (one frame, so that the frame limit
    does not decide).  With the default nu the acoustic limit h/c0 decides;
    with a nu whose viscous limit VISCOUS_DT_FACTOR h^2/nu is 10 times below
    h/c0 (still 10 times above the guard's floor 0.01 h/c0), the viscous one."""
    cfg = build_config(raw(), cases.names())
    fluid = {}
    if viscous:
        fluid = {"nu": 10.0 * VISCOUS_DT_FACTOR * cfg.h * cfg.c0}  # VISCOUS_DT_FACTOR h^2/nu = 0.1 h/c0
        cfg = build_config(raw(fluid=fluid), cases.names())
        assert VISCOUS_DT_FACTOR * cfg.h * cfg.h / cfg.fluid.nu == pytest.approx(0.1 * cfg.h / cfg.c0)
    dt = cfg.numerics.cfl * min(cfg.h / cfg.c0, VISCOUS_DT_FACTOR * cfg.h * cfg.h / cfg.fluid.nu)
    for factor, refused in ((1.0 + 1e-9, True), (1.0 - 1e-9, False)):
        t = MAX_STEPS * dt * factor
        sections = {"run": {"end_time": t}, "output": {"interval": t}, "fluid": fluid}
        if refused:
            with pytest.raises(ConfigError, match="time steps"):
                build_config(raw(**sections), cases.names())
        else:
            assert build_config(raw(**sections), cases.names()).run.end_time == t


def test_frame_count_limit_is_enforced_at_its_bound():
    """At most MAX_FRAMES frames (run.end_time / output.interval): exactly
    MAX_FRAMES is accepted, one more refused.  The interval 2^-10 s makes
    both quotients exact in binary."""
    interval = 2.0 ** -10
    for frames, refused in ((MAX_FRAMES, False), (MAX_FRAMES + 1, True)):
        sections = {"run": {"end_time": frames * interval}, "output": {"interval": interval}}
        assert sections["run"]["end_time"] / interval == frames
        if refused:
            with pytest.raises(ConfigError, match=f"output.interval = {interval:g}: .* frames to run.end_time "
                                                  f".*; at most {MAX_FRAMES} allowed"):
                build_config(raw(**sections), cases.names())
        else:
            assert build_config(raw(**sections), cases.names()).run.end_time == frames * interval


def test_paei_element_must_reach_the_nearest_neighbours():
    """Half-width a = paei_half_width h >= dx: the bound itself is allowed."""
    ok = build_config(raw(numerics={"h_factor": 1.25}, density={"paei_half_width": 0.8}), cases.names())
    assert ok.density.paei_half_width * ok.h == pytest.approx(ok.numerics.dx)
    with pytest.raises(ConfigError, match="paei_half_width = 0.79"):
        build_config(raw(numerics={"h_factor": 1.25}, density={"paei_half_width": 0.79}), cases.names())
