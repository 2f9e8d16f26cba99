"""Fuzzing the configuration loader and the CLI.

Contract: every malformed or hostile input (wrong types, huge, negative or
non-finite numbers, unknown or oddly named sections and keys, tables where
scalars belong, broken or non-UTF-8 TOML, absurd --set values, ...) ends in a
ConfigError with a one-line message, never in another exception; through the
CLI it is exit code 2 with exactly one line on stderr and no traceback.  A
configuration that passes validation can be built without exploding (the
particle count is capped, derived quantities are finite).

Two layers: seeded random mutations checked in-process (thousands of inputs,
counted and printed; run with -s to see the counts), and a few of the nastiest
inputs through ``python -m psph ... --show-config`` in subprocesses.
"""
from __future__ import annotations

import datetime
import math
import random
import tomllib
import warnings

import numpy as np
import pytest

from psph import cases
from psph.__main__ import make_parser
from psph.cli_config import config_from_args
from psph.config import MAX_PARTICLES, SECTIONS, Config, build_config, max_particles, merge, show
from psph.config_text import MAX_CASE_FILE_BYTES, parse_override, read_toml_file, to_toml
from psph.errors import ConfigError

from conftest import run_psph

SEED = 20240601
NAMES = cases.names()
BUILD_LIMIT = 20_000  # build (and check) valid configs of at most this many particles

FIELDS = {name: [f.name for f in cls.__dataclass_fields__.values()] for name, cls in SECTIONS.items()}


def base(name: str) -> dict:
    return merge({"case": name}, cases.get(name).DEFAULTS)


def deep_dict(depth: int) -> dict:
    d: dict = {}
    for _ in range(depth):
        d = {"a": d}
    return d


def deep_list(depth: int) -> list:
    v: list = []
    for _ in range(depth):
        v = [v]
    return v


DEEP_LIST, DEEP_DICT = deep_list(3000), deep_dict(3000)  # deeper than repr() can go
DEEP_TOML = {id(DEEP_LIST): "[" * 3000 + "]" * 3000, id(DEEP_DICT): "{a = " * 3000 + "{}" + "}" * 3000}

HOSTILE = [
    0, 1, -1, 7, 2 ** 31, 2 ** 63 - 1, 2 ** 63, -2 ** 63 - 1, 10 ** 30, 10 ** 400, -10 ** 400, 10 ** 5000,
    0.0, -0.0, 0.5, -1.5, 1e-320, 5e-324, 1e-12, 1e12, 1e154, 1e300, 1.7e308, -1.7e308,
    math.nan, math.inf, -math.inf, np.float64(0.01), np.int64(3), np.nan,
    True, False, None, "", " ", "x" * 100_000, "a\nb", "\x00", "\udcff", "\u2028", "0.01", "nan",
    "wendland", "cubic", "monaghan", "sum", "paei", "none", "delta", "shepard", "dam_break",
    "average", "linear",
    [], [1, 2], [[[]]], DEEP_LIST, {}, {"a": 1}, DEEP_DICT, (1,), {1, 2}, b"\xff",
    datetime.datetime(1979, 5, 27), datetime.date(2000, 1, 1), datetime.time(7, 32),
    object(),
]
ODD_KEYS = ["", " ", "dx ", "DX", "a.b", "numerics.dx", '"', "'", "\n", "a\nb", "\t", "\x00",
            "é", "\udcff", "\u2028", "k" * 10_000, 1, None, (1, 2), "[numerics]", "case"]


def check(label: str, fn):
    """fn() -> its result, or None after a ConfigError with a one-line message;
    anything else fails the test naming the input."""
    try:
        return fn()
    except ConfigError as exc:
        msg = str(exc)
        assert msg and len(msg.splitlines()) == 1 and "\r" not in msg, f"{label}: {msg!r}"
        return None
    except Exception as exc:  # noqa: BLE001 - the point of the test
        pytest.fail(f"{label}: {type(exc).__name__}: {str(exc)[:300]}")


def check_built(label: str, cfg: Config) -> None:
    """A valid config: written out and read back it is the same; a small one builds."""
    again = build_config(tomllib.loads(to_toml(cfg)), NAMES)
    assert again == cfg, label
    estimate = max_particles(cfg)
    assert estimate <= MAX_PARTICLES
    if estimate <= BUILD_LIMIT:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            setup = check(label + " [build]", lambda: cases.get(cfg.case).build(cfg))
        if setup is not None:
            assert setup.particles.n <= estimate, label


# ------------------------------------------------------------ random inputs

def random_value(rng: random.Random, old=None):
    r = rng.random()
    if r < 0.45 and isinstance(old, (int, float)) and not isinstance(old, bool) and abs(old) < 1e300:
        factor = rng.choice([0.5, 0.9, 1.1, 2.0, 10.0, 0.1, 1e-6, 1e6, -1.0, 0.0, 1e300, 1e-300])
        value = old * factor
        return int(value) if isinstance(old, int) and math.isfinite(value) and rng.random() < 0.5 else value
    if r < 0.55:
        return rng.uniform(-10, 10)
    if r < 0.6:
        return rng.randint(-5, 100)
    return rng.choice(HOSTILE)


def mutate(rng: random.Random, raw: dict) -> dict:
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in raw.items()}
    sections = list(SECTIONS)
    for _ in range(rng.randint(1, 3)):
        op = rng.random()
        sec = rng.choice(sections)
        table = raw.setdefault(sec, {})
        if not isinstance(table, dict):
            table = raw[sec] = {}
        if op < 0.55:  # change a known key
            key = rng.choice(FIELDS[sec])
            default = getattr(SECTIONS[sec](), key)
            table[key] = random_value(rng, table.get(key, default))
        elif op < 0.65:  # unknown or odd key
            table[rng.choice(ODD_KEYS)] = random_value(rng)
        elif op < 0.72:  # a section that is not a table, or an empty one
            raw[sec] = rng.choice([{}, [], 3, "tank", None, [{"dx": 0.01}], deep_list(50)])
        elif op < 0.78:  # unknown or odd section
            raw[rng.choice(ODD_KEYS + ["nonsense", "Numerics", "tank.extra"])] = rng.choice([{}, {"a": 1}, 1])
        elif op < 0.84:  # the case
            raw["case"] = rng.choice(list(NAMES) + [None, "", "Dam_Break", 3, ["dam_break"], "x" * 10_000])
        elif op < 0.88:
            raw.pop("case", None)
        elif op < 0.94:  # a key removed (the built-in default applies)
            table.pop(rng.choice(FIELDS[sec]), None)
        else:  # a whole section replaced by a nested structure
            table[rng.choice(FIELDS[sec])] = {"a": {"b": [1, {"c": math.nan}]}}
    return raw


def toml_key(key) -> str:
    key = str(key)
    if key and all(c.isalnum() and c.isascii() or c in "_-" for c in key):
        return key
    return toml_value(key)


def toml_value(v) -> str:
    if id(v) in DEEP_TOML:
        return DEEP_TOML[id(v)]
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v) if abs(v) < 10 ** 4000 else "0x" + "f" * 5000
    if isinstance(v, float):
        return "nan" if math.isnan(v) else "inf" if v == math.inf else "-inf" if v == -math.inf else repr(v)
    if isinstance(v, (datetime.date, datetime.time)):
        return v.isoformat()
    if isinstance(v, (list, tuple, set)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    s = str(v).encode("utf-8", "surrogatepass").decode("utf-8", "replace")
    return '"' + "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04x}"
                         for c in s) + '"'


def toml_text(raw: dict) -> str:
    lines = [f"{toml_key(k)} = {toml_value(v)}" for k, v in raw.items() if not isinstance(v, dict)]
    for k, v in raw.items():
        if isinstance(v, dict):
            lines.append(f"[{toml_key(k)}]")
            lines += [f"{toml_key(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


JUNK = [b"\xff", b"\xfe\xff", b"\xef\xbb\xbf", b"\x00", b"=", b"[", b"]", b"[[numerics]]", b"\n[numerics]\n",
        b"\"", b"'''", b"#", b"\r", b"\n", b"\xe2\x80\xa8", b"dx = 1\ndx = 2\n", b"a.b.c = 1\n",
        b"numerics.dx = 0.01\n", b"[" * 3000, b"{a=" * 2000, b"9" * 5000, b"1979-13-27", b"\\u00",
        b"case = 'hydrostatic'\n", b"\t", b"\x80\x80", "é".encode(), "\u2028".encode()]


def mutate_text(rng: random.Random, data: bytes) -> bytes:
    for _ in range(rng.randint(1, 4)):
        op, i = rng.random(), rng.randint(0, len(data))
        if op < 0.4:
            data = data[:i] + rng.choice(JUNK) + data[i:]
        elif op < 0.6:
            data = data[:i] + data[i + rng.randint(1, 20):]
        elif op < 0.75 and data:
            j = rng.randrange(len(data))
            data = data[:j] + bytes([rng.randrange(256)]) + data[j + 1:]
        elif op < 0.85:
            lines = data.split(b"\n")
            k = rng.randrange(len(lines))
            lines.insert(k, lines[k])  # a duplicated line: a duplicate key or table
            data = b"\n".join(lines)
        else:
            data = data[:i]  # truncated
    return data


SET_KEYS = [f"{s}.{k}" for s, ks in FIELDS.items() for k in ks] + [
    "numerics", "numerics.", ".dx", "numerics.dx.x", "numerics..dx", "Numerics.dx", "case.x", "case",
    "nonsense.key", "numerics. dx", " numerics.dx ", '"numerics".dx', "numerics.'dx'", "a\nb.c", "", "=",
    "tank.width=1", "numerics.dx" * 200]
SET_VALUES = ["0.01", "1", "-1", "0", "1e-300", "1e300", "1e999", "-1e999", "nan", "+inf", "-inf", "true",
              "false", "wendland", "'cubic'", '"paei"', "[]", "[1, 2]", "{}", "{a = 1}", "{a.b.c = 1}",
              "1979-05-27", "1979-13-27", "07:32:00", "", " ", "=", "==", "'", '"', '"\\n"', '"\\u0000"',
              "0x7fffffffffffffff", "0x8000000000000000", "9" * 400, "9" * 5000, "0x" + "f" * 990,
              "[" * 400 + "]" * 400, "[" * 2000, "{a=" * 300 + "1" + "}" * 300, "1\nx = 2", "0.01\n[tank]",
              "0.01 # comment", "1_000", "0b101", "0o17", "1__0", "01", "x" * 5000, "\udcff", "\x00", "\u2028",
              "paei\n", "1 2", "--dx"]
ARGV_PIECES = ["--dx", "--end-time", "--max-steps", "--set", "--out", "--quiet", "--show-config", "--list",
               "--bogus", "--s", "--", "-x", "nan", "inf", "-1", "0", "1e-9", "1e999", "abc", "", "a\nb",
               "9" * 5000, "numerics.dx=0.01", "numerics.dx", "=", "\udcff"]


def run_fuzz(label: str, count: int, make, counts: dict) -> None:
    for i in range(count):
        desc, fn = make(i)
        result = check(f"{label} #{i} {desc}", fn)
        counts["valid" if isinstance(result, Config) else "rejected"] += 1
        if isinstance(result, Config):
            check_built(f"{label} #{i} {desc}", result)


def report(label: str, counts: dict) -> None:
    print(f"\n{label}: {counts['valid'] + counts['rejected']} inputs tried "
          f"({counts['valid']} valid configs, {counts['rejected']} ConfigErrors)")


def test_fuzz_config_dicts():
    rng = random.Random(SEED)
    counts = {"valid": 0, "rejected": 0}

    def make(i):
        raw = mutate(rng, base(NAMES[i % len(NAMES)]))
        return show(raw), lambda: build_config(raw, NAMES)

    run_fuzz("config dicts", 3000, make, counts)
    report("config dicts", counts)
    assert counts["valid"] > 100 and counts["rejected"] > 1000


def test_fuzz_toml_files(tmp_path):
    rng = random.Random(SEED + 1)
    path = tmp_path / "case.toml"
    counts = {"valid": 0, "rejected": 0}

    def make(i):
        raw = mutate(rng, base(NAMES[i % len(NAMES)])) if rng.random() < 0.7 else base(NAMES[i % len(NAMES)])
        data = toml_text(raw).encode("utf-8", "surrogatepass")
        if i % 2 or data == toml_text(base(NAMES[i % len(NAMES)])).encode():
            data = mutate_text(rng, data)
        path.write_bytes(data)

        def load():
            check(f"read_toml_file {data[:200]!r}", lambda: read_toml_file(path))
            return config_from_args(make_parser().parse_args([str(path)]))
        return repr(data[:300]), load

    run_fuzz("TOML files", 2000, make, counts)
    report("TOML case files", counts)
    assert counts["valid"] > 50 and counts["rejected"] > 500


def test_fuzz_set_overrides_and_argv():
    rng = random.Random(SEED + 2)
    counts = {"valid": 0, "rejected": 0}

    def make(i):
        if i % 4 == 3:  # random command lines
            argv = [rng.choice(list(NAMES) + ["", "no_such_case", "x.toml"])]
            argv += [rng.choice(ARGV_PIECES) for _ in range(rng.randint(0, 5))]
            argv = [a for a in argv if a != "--list"] + ["--show-config"]
        else:
            sets = [f"{rng.choice(SET_KEYS)}={rng.choice(SET_VALUES)}" if rng.random() < 0.9 else
                    rng.choice(SET_KEYS + SET_VALUES) for _ in range(rng.randint(1, 3))]
            argv = [rng.choice(NAMES)] + [x for s in sets for x in ("--set", s)]
        return show(argv), lambda: config_from_args(make_parser().parse_args(argv))

    run_fuzz("--set and argv", 2000, make, counts)
    report("--set overrides and command lines", counts)
    assert counts["valid"] > 50 and counts["rejected"] > 500  # the fuzzer must still reach valid configs


# ----------------------------------------------------- hand-written cases

def cfg_of(*argv):
    return config_from_args(make_parser().parse_args(list(argv)))


def raw_with(name="dam_break", **sections):
    return merge(base(name), sections)


@pytest.mark.parametrize("sections, words", [
    ({"numerics": {"dx": 10 ** 400}}, ["numerics.dx", "finite"]),
    ({"numerics": {"dx": 10 ** 5000}}, ["numerics.dx", "<int>", "finite"]),
    ({"run": {"max_steps": 2 ** 63}}, ["run.max_steps", "64-bit"]),
    ({"numerics": {"wall_layers": 10 ** 5000}}, ["numerics.wall_layers", "64-bit"]),
    ({"numerics": {"wall_layers": 10 ** 9}}, ["numerics.wall_layers", "particles", str(MAX_PARTICLES)]),
    ({"numerics": {"dx": 5e-5}}, ["numerics.dx", "particles", str(MAX_PARTICLES)]),
    ({"tank": {"width": 1e6}}, ["numerics.dx", "particles"]),
    ({"numerics": {"dx": 5e-324}}, ["numerics.dx", "too fine"]),
    ({"fluid": {"c0": 1e200}}, ["Tait", "c0 = 1e+200", "finite"]),
    ({"fluid": {"c0_factor": 1e-300}}, ["Tait", "positive"]),
    ({"fluid": {"gravity": 1e308, "c0_factor": 1e308}}, ["Tait"]),
    ({"tank": {"width": 1e300, "height": 1e300, "water_width": 1e300, "water_depth": 1e300},
      "numerics": {"dx": 1e299}, "fluid": {"c0": 1.0}}, ["particle mass", "numerics.dx"]),
    ({"numerics": {"a\nb": 1}}, ["numerics.a\\nb", "allowed keys"]),
    ({"numerics": {"k" * 10_000: 1}}, ["unknown key numerics.kkk", "..."]),
    ({"a\u2028b": {}}, ["[a\\u2028b]", "allowed sections"]),
    ({"numerics": {"dx": deep_dict(100_000)}}, ["numerics.dx", "expected a number"]),
    ({"numerics": {"kernel": "x" * 1_000_000}}, ["numerics.kernel", "...", "'wendland'"]),
    ({"numerics": {"dx": [0.01]}}, ["numerics.dx", "expected a number"]),
    ({"tank": []}, ["[tank]", "table"]),
    ({"case": None}, ["case = None", "allowed values"]),
    ({"case": "x" * 100_000}, ["case = 'xxx", "...", "dam_break"]),
])
def test_hostile_dicts(sections, words):
    with pytest.raises(ConfigError) as err:
        build_config(raw_with(**sections), NAMES)
    msg = str(err.value)
    assert len(msg.splitlines()) == 1 and len(msg) < 500, msg
    for w in words:
        assert w in msg, msg


@pytest.mark.parametrize("raw", [None, [], "dam_break", 3, [("case", "dam_break")]])
def test_config_that_is_not_a_table(raw):
    with pytest.raises(ConfigError, match="must be a table"):
        build_config(raw, NAMES)


def test_particle_cap_is_an_upper_bound_and_lets_big_runs_pass():
    # just below the cap: valid (not built here); just above: rejected
    cfg = build_config(raw_with("hydrostatic", numerics={"dx": 1 / 3200}), NAMES)
    assert 0.5 * MAX_PARTICLES < max_particles(cfg) <= MAX_PARTICLES
    with pytest.raises(ConfigError, match="particles"):
        build_config(raw_with("hydrostatic", numerics={"dx": 2e-4}), NAMES)
    for name in NAMES:  # the estimate bounds what the case builds (dx dividing its water block)
        cfg = build_config(raw_with(name, numerics={"dx": 0.0292 if name == "dam_break" else 0.025}), NAMES)
        assert cases.get(name).build(cfg).particles.n <= max_particles(cfg)


@pytest.mark.parametrize("text, words", [
    ("", ["'case'"]),
    (b"\xff\xfe", ["not UTF-8"]),
    ("a = " + "[" * 5000 + "]" * 5000, ["not valid TOML", "nested too deeply"]),
    ("a = " + "{b=" * 5000 + "1" + "}" * 5000, ["not valid TOML", "nested too deeply"]),
    ('case = "dam_break"\n[numerics]\ndx = ' + "9" * 5000, ["not valid TOML", "too many digits"]),
    ('case = "dam_break"\n[run]\nmax_steps = 0x' + "f" * 5000, ["run.max_steps", "64-bit"]),
    ('case = "dam_break"\n[numerics]\ndx = 0x' + "f" * 5000, ["numerics.dx", "finite"]),
    ("a" + ".a" * (MAX_CASE_FILE_BYTES // 2) + " = 1", ["larger than"]),
    ('case = "dam_break"\n[numerics]\ndx = 0.01\ndx = 0.02\n', ["not valid TOML"]),
    ('case = "dam_break"\n[numerics]\n[numerics]\n', ["not valid TOML"]),
    ('case = "dam_break"\n[numerics]\n"a\\nb" = 1\n', ["numerics.a\\nb"]),
    ('case = "dam_break"\n"numerics.dx" = 0.01\n', ["unknown section [numerics.dx]"]),
    ('case = "dam_break"\nnumerics.dx.x = 0.01\n', ["numerics.dx", "expected a number"]),
    ('case = "dam_break"\n[[numerics]]\ndx = 0.01\n', ["[numerics]", "table"]),
    ('case = "dam_break"\n[numerics]\n', None),  # empty table: the defaults
    ('case = "dam_break"\n[a' + ".b" * 3000 + "]\n", ["unknown section [a]"]),
    ('case = "dam_break\\n"\n', ["case = 'dam_break\\n'", "built-in case"]),
    ('case = "' + "x" * 20_000 + '"\n', ["case = 'xxx", "..."]),
    ('case = ["dam_break"]\n', ["'case'", "built-in case"]),
    ('case = "dam_break"\nnumerics = 0.01\n', ["[numerics]", "table"]),
    ('case = "dam_break"\n[numerics]\ndx = nan\n', ["numerics.dx", "finite"]),
    ('case = "dam_break"\n[numerics]\ndx = -inf\n', ["numerics.dx", "finite"]),
    ('case = "dam_break"\n[numerics]\ndx = 1979-05-27\n', ["numerics.dx", "expected a number"]),
    ("\ufeffcase = 'dam_break'\n", ["not valid TOML"]),
])
def test_hostile_case_files(tmp_path, text, words):
    f = tmp_path / "c.toml"
    f.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    if words is None:
        assert isinstance(cfg_of(str(f)), Config)
        return
    with pytest.raises(ConfigError) as err:
        cfg_of(str(f))
    msg = str(err.value)
    assert len(msg.splitlines()) == 1, msg
    for w in words:
        assert w in msg, msg


def test_hostile_paths(tmp_path):
    for arg, word in [(str(tmp_path), "is not a regular file"), (str(tmp_path / "no.toml"), "does not exist"),
                      ("x" * 5000 + ".toml", "does not exist"), ("x" * 5000, "unknown case"),
                      (str(tmp_path / "a\nb.toml"), "a\\nb.toml"), ("x\0.toml", "does not exist")]:
        with pytest.raises(ConfigError) as err:
            cfg_of(arg)
        assert len(str(err.value).splitlines()) == 1 and word in str(err.value), str(err.value)[:300]


@pytest.mark.parametrize("text, words", [
    ("numerics.dx=0.01\nrun.end_time=9", ["single TOML value"]),
    ("numerics.dx=0.01\n[tank]", ["single TOML value"]),
    ("numerics.dx=" + "9" * 5000, ["longer than"]),
    ("numerics.dx=" + "[" * 450 + "]" * 450, ["numerics.dx"]),  # too deep, or not a number
    ("numerics.dx=" + "9" * 900, ["numerics.dx", "finite"]),
    ("numerics.wall_layers=0x" + "f" * 900, ["numerics.wall_layers", "64-bit"]),
    ("numerics.dx=1e999", ["numerics.dx", "finite"]),
    ("numerics.dx={a.b = 1}", ["numerics.dx", "expected a number"]),
    ("numerics.kernel=cubic\n", None),
    ("numerics.dx=0.0073 # a comment", None),
    ("numerics.a\nb=1", ["numerics.a\\nb"]),
    ("a\nb.c=1", ["[a\\nb]"]),
    ("numerics.dx.x=1", ["section.key"]),
    ("numerics=1", ["section.key"]),
    ("=1", ["section.key"]),
    ("numerics.dx", ["section.key=value"]),
    ("numerics.dx=", ["numerics.dx", "expected a number"]),
    ("numerics.\udcff=1", ["numerics.\\udcff"]),
])
def test_hostile_set_values(text, words):
    if words is None:
        assert isinstance(cfg_of("dam_break", "--set", text), Config)
        return
    with pytest.raises(ConfigError) as err:
        cfg_of("dam_break", "--set", text)
    msg = str(err.value)
    assert len(msg.splitlines()) == 1 and len(msg) < 500, msg
    for w in words:
        assert w in msg, msg


def test_override_is_one_value():
    assert parse_override("run.max_steps=5") == {"run": {"max_steps": 5}}
    with pytest.raises(ConfigError, match="single TOML value"):
        parse_override("run.max_steps=5\nrun.end_time=1")


# ----------------------------------------------------------- through the CLI

def _nasty_cli_cases(tmp_path):
    def file(name: str, content: str | bytes) -> str:
        p = tmp_path / name
        p.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
        return str(p)

    return [
        [file("empty.toml", "")],
        [file("binary.toml", b'case = "dam_break"\n\xff\xfe\x00[numerics]\n')],
        [file("deep.toml", "a = " + "[" * 10_000 + "]" * 10_000)],
        [file("deepinline.toml", "a = " + "{b=" * 5000 + "1" + "}" * 5000)],
        [file("bigint.toml", 'case = "dam_break"\n[numerics]\ndx = ' + "9" * 5000)],
        [file("bighex.toml", 'case = "dam_break"\n[run]\nmax_steps = 0x' + "f" * 8000)],
        [file("nlkey.toml", 'case = "dam_break"\n[numerics]\n"a\\nb\\u2028c" = 1\n')],
        [file("dotted.toml", "a" + ".a" * 60_000 + " = 1")],
        [file("dup.toml", 'case = "dam_break"\n[numerics]\ndx = 0.01\ndx = 0.01\n')],
        [str(tmp_path)],
        ["dam_break", "--set", "numerics.dx=1e-6"],
        ["dam_break", "--set", "numerics.wall_layers=9223372036854775807"],
        ["dam_break", "--set", "fluid.c0=1e200"],
        ["dam_break", "--set", "numerics.dx=0.01\nrun.end_time=9"],
        ["dam_break", "--set", "numerics.dx=" + "{a=" * 300 + "1" + "}" * 300],
        ["dam_break", "--set", "numerics.dx=" + "x" * 100_000],
        ["dam_break", "--dx", "nan", "--end-time", "1e999"],
        ["dam_break", "unexpected\nargument", "--bogus"],
    ]


def test_cli_nastiest_inputs_exit_2_one_line(tmp_path):
    argvs = _nasty_cli_cases(tmp_path)
    for argv in argvs:
        res = run_psph(argv + ["--show-config"], timeout=60)
        shown = repr(argv)[:200]
        assert res.returncode == 2, (shown, res.returncode, res.stderr[-2000:])
        assert "Traceback" not in res.stderr, (shown, res.stderr[-2000:])
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("psph: error: "), (shown, res.stderr[-2000:])
        assert res.stdout == "", (shown, res.stdout[:500])
    print(f"\nCLI: {len(argvs)} nasty inputs tried, all exit 2 with one stderr line")
