"""run/test's split of the serial suite into shards (tests/shards.py and the
--shard option in conftest.py): every test runs in exactly one shard."""
import subprocess
import sys

import pytest

from conftest import ROOT
from shards import DEFAULT_SECONDS, MODULE_SECONDS, ShardSpecError, assign, parse_shard

MODULES = sorted([*MODULE_SECONDS, "test_new_a.py", "test_new_b.py"])  # two not in the table


def cost(module):
    return MODULE_SECONDS.get(module, DEFAULT_SECONDS)


@pytest.mark.parametrize("n", [1, 2, 3, 7])
def test_each_module_goes_to_one_shard_whatever_the_order(n):
    owner = assign(MODULES, n)
    assert sorted(owner) == MODULES and set(owner.values()) <= set(range(n))
    assert assign(list(reversed(MODULES)) + MODULES[:3], n) == owner


@pytest.mark.parametrize("n", [2, 3])
def test_shards_are_balanced_to_within_one_module(n):
    """Greedy list scheduling's bound: the fullest shard took its last
    module when it was the emptiest, so the loads differ by at most the
    largest module's cost."""
    owner = assign(MODULES, n)
    load = [sum(cost(m) for m in MODULES if owner[m] == s) for s in range(n)]
    assert max(load) - min(load) <= max(cost(m) for m in MODULES)


@pytest.mark.parametrize("text", ["2/2", "-1/2", "0/0", "1", "a/2", "0/2/3", ""])
def test_bad_shard_specs_are_refused(text):
    with pytest.raises(ShardSpecError, match="--shard"):
        parse_shard(text)


def collected(*args):
    res = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
                          *args], capture_output=True, text=True, cwd=str(ROOT), timeout=300)
    return res, {line for line in res.stdout.splitlines() if "::" in line}


def test_the_shards_partition_the_collected_suite():
    _, everything = collected()
    parts = [collected("--shard", f"{k}/2")[1] for k in range(2)]
    assert parts[0] and parts[1] and not parts[0] & parts[1]
    assert parts[0] | parts[1] == everything


def test_a_bad_shard_option_is_a_usage_error():
    res, _ = collected("--shard", "3/2")
    assert res.returncode == 4 and "--shard '3/2': need 0 <= K < N" in res.stderr
