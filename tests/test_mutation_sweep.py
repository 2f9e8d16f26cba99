"""run/mutation_sweep.py stays usable: each mutant's text occurs exactly
once in its file (a refactor that moves or rewords it made the mutant
"stale", and the sweep reported 0 of 1 killed until it was updated), and
the tests it runs exist.  Running the sweep itself takes minutes: it is a
command, not a test."""
import importlib.util

import pytest

from conftest import ROOT


def sweep():
    spec = importlib.util.spec_from_file_location("mutation_sweep", ROOT / "run" / "mutation_sweep.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # defines MUTANTS; main() runs only as a script
    return module


MUTANTS = sweep().MUTANTS


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_each_mutant_applies_to_the_code_as_it_is(name):
    file, old, new, tests = MUTANTS[name]
    assert old != new
    assert (ROOT / file).read_text().count(old) == 1, f"{name} is stale: update its text or file"
    for test in tests:
        path, _, function = test.partition("::")
        assert (ROOT / path).is_file(), f"{name} runs {test}, which does not exist"
        # a renamed test would make pytest exit 4, which the sweep reports as not killed
        assert not function or f"def {function}(" in (ROOT / path).read_text(), f"{name}: no {test}"
