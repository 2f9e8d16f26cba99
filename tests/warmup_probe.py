"""Which numba kernels compile after the warm-up?  Run under mpirun:

    mpirun -n 2 python tests/warmup_probe.py OUT_DIR

Records every psph.physics kernel's compiled signatures right after
psph.physics.warmup.compile_kernels (which runs on rank 0 first, so that
only one process writes numba's cache), then runs short 2-rank dam-break
and floating-body cases.  A kernel that gains a signature during those runs
was compiled by every rank at once, writing the cache concurrently.  Prints
"NEW <kernel>" for each on rank 0 and exits 1 if there is any.
"""
import importlib
import pkgutil
import sys
from pathlib import Path

import psph.physics
import psph.runner as runner
from psph.cli_config import config_from_args
from psph.__main__ import make_parser
from psph.parallel.comm import Comm


def kernels() -> dict:
    out = {}
    for info in pkgutil.iter_modules(psph.physics.__path__):
        module = importlib.import_module(f"psph.physics.{info.name}")
        for name, obj in vars(module).items():
            if hasattr(obj, "signatures") and getattr(obj, "__module__", "") == module.__name__:
                out[f"{module.__name__}.{name}"] = obj
    return out


def main() -> int:
    out_dir = Path(sys.argv[1])
    after_warmup: dict[str, int] = {}
    real_compile = runner.compile_kernels

    def recording_compile() -> None:
        real_compile()
        after_warmup.update({k: len(d.signatures) for k, d in kernels().items()})

    runner.compile_kernels = recording_compile
    comm = Comm()
    new: set[str] = set()
    for case in ("dam_break", "floating_body"):
        after_warmup.clear()
        cli = make_parser().parse_args([case, "--max-steps", "60", "--set", "output.interval=1000"])
        runner.run_case(config_from_args(cli), comm, out_dir / case, quiet=True)
        new |= {k for k, d in kernels().items() if len(d.signatures) > after_warmup.get(k, 0)}
    found = sorted(set().union(*comm.allgather(new)))
    if comm.rank == 0:
        for k in found:
            print("NEW", k)
        print(f"{len(after_warmup)} kernels checked")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
