"""Keep the heap memory a time step frees for the next step (glibc).

Every step allocates and frees the same few dozen particle-sized arrays:
the re-sorted particle fields, the predicted fields, the view with its
ghosts, the kernels' work arrays.  glibc's malloc hands freed memory at the
top of the heap back to the kernel once more than its trim threshold is
free, and serves large blocks with fresh mmaps; either way the next step
touches zero-filled new pages.  On the 87,218-particle dam break that was
about 1,300 page faults (5 MB) per step and 20% of a one-rank step (0.417
against 0.331 us per particle-step, interleaved runs; README, "Speed").
Raising both thresholds keeps the memory for reuse; the price is that a
process keeps up to TRIM_THRESHOLD (1 GiB) of freed heap memory, e.g. after
the case builder's temporary full particle set, instead of returning it.
"""
from __future__ import annotations

import ctypes

M_TRIM_THRESHOLD = -1  # glibc <malloc.h>
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_MAX = 32 * 1024 * 1024  # glibc's largest accepted value on 64-bit
TRIM_THRESHOLD = 1024 * 1024 * 1024


def keep_freed_heap() -> bool:
    """Raise glibc's mmap threshold to its maximum (32 MiB) and its trim
    threshold to 1 GiB for this process.  Returns False (and changes
    nothing) where the C library has no ``mallopt``."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_MAX)) and \
        bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
