"""Run the psph CLI with one blow-up cause injected on rank 1 only.

    mpirun -n 2 python tests/inject_blowup.py CAUSE STEP psph-arguments...

CAUSE is nan (a NaN velocity), density (a fluid density of 2 rho0),
low (a fluid density of rho0 / 2), outside (a particle moved out of the
domain box) or dt (a particle at 1e5 m/s, which collapses the time step).
It is applied to rank 1's first fluid particle just before the blow-up
guard of step STEP looks at the state.
"""
import sys

import numpy as np
from mpi4py import MPI

import psph.solver as solver


def main() -> int:
    cause, step, argv = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    rank = MPI.COMM_WORLD.Get_rank()
    current = {"step": 0}
    real_advance, real_check = solver.advance, solver.check_state

    def advance(state, dom, prm, dt):
        current["step"] = state.step + 1
        return real_advance(state, dom, prm, dt)

    def check_state(dom, owned, prm):
        if rank == 1 and current["step"] == step and owned.n:
            k = int(np.argmax(owned.kind == 0))
            if cause == "nan":
                owned.vy[k] = np.nan
            elif cause == "density":
                owned.rho[k] = 2.0 * prm.rho0
            elif cause == "low":
                owned.rho[k] = 0.5 * prm.rho0
            elif cause == "outside":
                owned.x[k] = prm.box[1] + 1.0
            elif cause == "dt":
                owned.vx[k] = 1e5
            else:
                raise ValueError(f"unknown cause {cause}")
        return real_check(dom, owned, prm)

    solver.advance, solver.check_state = advance, check_state
    from psph.__main__ import main as psph_main

    return psph_main(argv)


if __name__ == "__main__":
    sys.exit(main())
