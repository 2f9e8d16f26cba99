"""Splitting the serial test suite into shards that run side by side.

run/test runs the serial suite as two pytest processes at once, one per core
(``--shard 0/2`` and ``--shard 1/2``): most tests are in-process runs on one
core, so one process leaves the second core idle.  A shard is a set of whole
test modules, so a module's fixtures (its physics runs) are computed once.

The split must be the same in every shard process, with nothing shared but
the command line: it depends only on the collected module names and a
static cost per module.  The costs are each module's measured seconds (see
``MODULE_SECONDS``); a module not in the table counts as ``DEFAULT_SECONDS``.  A stale table costs balance, never tests:
every collected module goes to exactly one shard whatever the table says.
"""
from __future__ import annotations

# seconds per module, as run/test runs them (both shards side by side):
# `run/test --durations=0`, each test's setup, call and teardown summed per
# module; 2026-12-18, this machine (Debian 12 VM, 2 cores)
MODULE_SECONDS: dict[str, float] = {
    "test_floating_body.py": 193, "test_restart.py": 172, "test_density_physics.py": 114,
    "test_signals.py": 71, "test_rank_independence.py": 41, "test_blowup.py": 28,
    "test_stale_semaphore.py": 24, "test_fuzz_config.py": 23, "test_config.py": 21,
    "test_folder_lock.py": 17, "test_memory.py": 16, "test_fault.py": 12, "test_gate.py": 10,
    "test_shards.py": 9, "test_dam_break.py": 8, "test_hydrostatic.py": 6,
    "test_migration_3ranks.py": 3, "test_provenance.py": 2, "test_postproc_input.py": 2,
}

DEFAULT_SECONDS = 1.0  # the other modules: unit tests, under a second each


class ShardSpecError(ValueError):
    """A --shard value that is not K/N with 0 <= K < N."""


def parse_shard(text: str) -> tuple[int, int]:
    """``"K/N"`` -> (K, N): shard K (counted from 0) of N."""
    try:
        k_text, n_text = text.split("/")
        k, n = int(k_text), int(n_text)
    except ValueError:
        raise ShardSpecError(f"--shard {text!r}: expected K/N, e.g. 0/2") from None
    if not 0 <= k < n:
        raise ShardSpecError(f"--shard {text!r}: need 0 <= K < N")
    return k, n


def assign(modules: list[str], n: int) -> dict[str, int]:
    """Each module's shard, balancing the shards' total cost.

    Longest processing time first: the modules in descending cost (ties by
    name, so the order does not depend on the collection order), each onto
    the shard with the least cost so far (ties to the lowest index).  Its
    makespan is at most 4/3 of the best split's (Graham 1969).
    """
    order = sorted(set(modules), key=lambda m: (-MODULE_SECONDS.get(m, DEFAULT_SECONDS), m))
    load = [0.0] * n
    owner = {}
    for module in order:
        shard = min(range(n), key=lambda s: (load[s], s))
        owner[module] = shard
        load[shard] += MODULE_SECONDS.get(module, DEFAULT_SECONDS)
    return owner
