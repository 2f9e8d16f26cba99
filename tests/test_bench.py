"""The benchmark's command line (the timings themselves are benchmarks, not tests)."""
import pytest

from psph.bench import _parse_variant


def test_variant_is_a_label_and_its_overrides():
    assert _parse_variant("shepard=density.correction=shepard,density.every=20") == \
        ("shepard", ["density.correction=shepard", "density.every=20"])


@pytest.mark.parametrize("bad", ["paei", "=density.correction=paei", "paei="])
def test_malformed_variant_is_a_clear_error(bad):
    with pytest.raises(SystemExit, match="expected LABEL=SECTION.KEY=VALUE"):
        _parse_variant(bad)
