"""The TOML case files under run/ are accepted and equal the built-in cases
exactly, every float to the last bit, so that ``python -m psph run/CASE.toml``
and ``python -m psph CASE`` are the same run bit for bit."""
import pytest

from psph.__main__ import make_parser
from psph.cli_config import config_from_args

from conftest import ROOT


@pytest.mark.parametrize("name", ["hydrostatic", "dam_break", "floating_body"])
def test_case_file_equals_builtin(name):
    from_file = config_from_args(make_parser().parse_args([str(ROOT / "run" / f"{name}.toml")]))
    builtin = config_from_args(make_parser().parse_args([name]))
    for section in from_file.__dataclass_fields__:
        a, b = getattr(from_file, section), getattr(builtin, section)
        assert a == b, (section, a, b)
    assert from_file == builtin
