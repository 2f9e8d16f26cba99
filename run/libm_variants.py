#!/usr/bin/env python3
"""How often glibc's CPU-specific variants of pow, sin and cos disagree.

    .venv/bin/python run/libm_variants.py

glibc picks, by the CPU it finds, a variant of some libm functions built
with fused multiply-adds or one without.  psph calls pow (the inverse Tait
EOS of the wall particles) and sin/cos (a body's rotation), so the last
digits of a run depend on that choice (README, "Reproducing the study").
This script evaluates the same arguments in this process and in a child
whose glibc is told to use the variants without FMA
(GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F), and counts the
results that differ and by how many units in the last place.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

N = 1_000_000
TUNABLES = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F"


def evaluate() -> np.ndarray:
    """pow(x, 1/7) for x in [0.7, 1.3] (the EOS's range), then sin and cos
    for angles in [-3.2, 3.2], each through Python's math (libm)."""
    rng = np.random.default_rng(0)
    x = rng.uniform(0.7, 1.3, N)
    angles = rng.uniform(-3.2, 3.2, N)
    return np.array([math.pow(v, 1.0 / 7.0) for v in x] + [math.sin(v) for v in angles]
                    + [math.cos(v) for v in angles])


def main() -> int:
    if len(sys.argv) > 1:  # the child: write its results
        np.save(sys.argv[1], evaluate())
        return 0
    here = evaluate()
    env = dict(os.environ, GLIBC_TUNABLES=TUNABLES)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "other.npy"
        subprocess.run([sys.executable, __file__, str(out)], env=env, check=True)
        other = np.load(out)
    for name, part in (("pow(x, 1/7)", slice(0, N)), ("sin", slice(N, 2 * N)), ("cos", slice(2 * N, 3 * N))):
        a, b = here[part], other[part]
        differ = a != b
        ulps = np.abs(a[differ] - b[differ]) / np.spacing(np.abs(a[differ])) if differ.any() else np.zeros(1)
        print(f"{name:12s} differs in {int(differ.sum()):5d} of {N} arguments, by at most {ulps.max():.0f} ulp")
    return 0


if __name__ == "__main__":
    sys.exit(main())
