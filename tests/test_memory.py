"""The heap settings of psph.memory: freed particle-sized arrays are reused."""
import subprocess
import sys

import pytest

# A round allocates and frees 15 arrays of 87,218 doubles (about the particle fields
# of the benchmark's large case, 10.5 MB, 2,550 pages).  With the memory kept,
# only the first round faults its pages in; the later ones reuse them.
ROUNDS = """
import resource, sys
import numpy as np
from psph.memory import keep_freed_heap
if sys.argv[1] == "keep" and not keep_freed_heap():
    print("unsupported"); raise SystemExit
def one_round():
    arrays = [np.ones(87218) for _ in range(15)]
    del arrays
one_round()
f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    one_round()
print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0) / 20)
"""
PAGES_PER_ROUND = 15 * 87218 * 8 / 4096


def faults_per_round(mode: str) -> str:
    out = subprocess.run([sys.executable, "-c", ROUNDS, mode], capture_output=True, text=True,
                         check=True)
    return out.stdout.strip()


def test_kept_heap_reuses_freed_arrays():
    kept = faults_per_round("keep")
    if kept == "unsupported":
        pytest.skip("no mallopt in this C library")
    # allow 2% of a round's pages (interpreter noise); without the setting a round
    # faults in most of its pages again (asserted below, so the test can tell)
    assert float(kept) < 0.02 * PAGES_PER_ROUND, kept
    assert float(faults_per_round("default")) > 0.5 * PAGES_PER_ROUND


PEAK = """
import resource, sys
from psph.__main__ import main
code = main(sys.argv[1:])
print("peak kB", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "code", code)
"""


def test_memory_estimate_bounds_a_real_run(tmp_path):
    """The estimate behind the out-of-memory refusal is an upper bound of the
    peak resident memory of an actual run (dam break, a/80: 92k particles),
    one that compiles its kernels into an empty numba cache (the worst case)."""
    from conftest import ROOT, mpi_env
    from psph.memory import node_memory_estimate
    env = dict(mpi_env(), NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    res = subprocess.run([sys.executable, "-c", PEAK, "dam_break", "--dx", "0.00073",
                          "--max-steps", "5", "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=600, env=env, cwd=str(ROOT))
    assert "code 0" in res.stdout, res.stderr[-3000:]
    n = int(res.stdout.split(" particles, ")[0].rsplit(" ", 1)[-1])
    peak = 1024 * int(res.stdout.split("peak kB ")[1].split()[0])  # ru_maxrss is in kB on Linux
    print(f"{n} particles: peak {peak / 2**20:.0f} MiB, estimate {node_memory_estimate(n, 1, 1) / 2**20:.0f} MiB")
    assert n > 90000 and peak <= node_memory_estimate(n, 1, 1)


def test_a_run_too_big_for_the_node_is_refused():
    from psph.errors import ConfigError
    from psph.memory import check_memory, node_memory_estimate
    need = node_memory_estimate(10 ** 7, 2, 2)
    check_memory(10 ** 7, 2, 2, available=int(need) + 1)
    with pytest.raises(ConfigError, match=r"10000000 particles on 2 rank\(s\) of this node need about"):
        check_memory(10 ** 7, 2, 2, available=int(need) - 1)


def test_the_owned_particles_of_all_nodes_add_up_to_the_whole_set():
    """node_memory_estimate's terms: per rank on the node BYTES_PER_RANK plus
    BYTES_PER_BUILT for every particle of the whole set (each rank builds
    it before the distribution), one BYTES_COMPILE per node, and
    BYTES_PER_OWNED per particle the node's ranks own: ranks_on_node /
    n_ranks of them, evenly spread.  So two nodes of 2 ranks each need
    together what one node of all 4 needs, plus the second node's compile:
    the owned particles add up to the whole set either way."""
    from psph.memory import BYTES_COMPILE, BYTES_PER_BUILT, BYTES_PER_OWNED, BYTES_PER_RANK, \
        node_memory_estimate
    n = 10 ** 6
    assert 2 * node_memory_estimate(n, 4, 2) == pytest.approx(node_memory_estimate(n, 4, 4) + BYTES_COMPILE,
                                                              rel=1e-12)
    assert node_memory_estimate(n, 4, 4) == pytest.approx(
        4 * (BYTES_PER_RANK + BYTES_PER_BUILT * n) + BYTES_COMPILE + BYTES_PER_OWNED * n, rel=1e-12)


def test_the_memory_available_is_the_smaller_of_the_ram_and_the_cgroup_limit(monkeypatch):
    """physical_memory: the node's RAM, or a smaller cgroup (container,
    batch job) limit; a cgroup without a limit ("max") leaves the RAM."""
    import io

    from psph import memory

    gib = 1024 ** 3
    pages = {"SC_PAGE_SIZE": 4096, "SC_PHYS_PAGES": 64 * gib // 4096}  # 64 GiB of RAM
    monkeypatch.setattr(memory.os, "sysconf", lambda name: pages[name])
    cgroup = {"text": str(gib)}

    def fake_open(path, *args, **kwargs):
        if path == "/sys/fs/cgroup/memory.max":
            return io.StringIO(cgroup["text"] + "\n")
        raise FileNotFoundError(path)

    monkeypatch.setattr(memory, "open", fake_open, raising=False)
    assert memory.physical_memory() == gib
    cgroup["text"] = str(128 * gib)  # a limit above the RAM does not give more
    assert memory.physical_memory() == 64 * gib
    cgroup["text"] = "max"
    assert memory.physical_memory() == 64 * gib
