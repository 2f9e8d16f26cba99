"""Stop requests by signal: what batch systems send before killing a job.

SIGTERM, SIGINT and SIGUSR1 only set a flag; the time loop polls it after
every step (agreeing over all ranks, so every rank stops after the same
step), writes a checkpoint and the output, and ends with exit code 4.  A
second signal before that takes the signal's usual action (Ctrl-C twice
aborts at once), unless it is the same signal within DUPLICATE_SECONDS of
the first: one request often arrives twice, e.g. ``timeout`` signals both
mpirun and its process group (so each rank gets it directly and forwarded).

Open MPI's mpirun forwards SIGTERM and SIGINT to the ranks and sends SIGKILL
about one second later (the MCA parameter odls_base_sigkill_timeout, e.g.
``OMPI_MCA_odls_base_sigkill_timeout=30``, delays both the forwarding and
the kill); it forwards SIGUSR1 without killing.  Batch systems that signal
every process of the job (e.g. Slurm's ``scancel --signal=TERM``) reach the
ranks directly.
"""
from __future__ import annotations

import os
import signal
import threading
import time
from types import FrameType

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1)
DUPLICATE_SECONDS = 0.25  # forwarded copies arrive within milliseconds; a person is slower


class StopRequest:
    """Context manager installing the stop handlers (main thread only;
    elsewhere, e.g. inside a test runner's worker thread, it does nothing).
    Re-entering an active instance is a no-op, so the CLI can cover the whole
    process (a signal during set-up or final output must not kill it) and the
    time loop the same instance.

    With ``ignore_after=True`` the outermost exit ignores the stop signals
    instead of putting the previous handlers back: for a process that ends
    right after (the CLI, once MPI is finalized).  Python resets its own
    handlers to the default action early in the interpreter's exit, before
    the modules are torn down (tens of ms), and a stop signal then would
    kill a job whose results are complete; an ignored signal stays ignored."""

    def __init__(self, ignore_after: bool = False) -> None:
        self._first: tuple[int, float] | None = None  # (signal, monotonic time)
        self._previous: dict[int, object] = {}
        self._depth = 0
        self._ignore_after = ignore_after

    @property
    def requested(self) -> bool:
        return self._first is not None

    @property
    def signal_name(self) -> str | None:
        """The name of the signal that requested the stop (None: none yet)."""
        return signal.Signals(self._first[0]).name if self._first else None

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        now = time.monotonic()
        if self._first is None:
            self._first = (signum, now)
            return
        if self._first[0] == signum and now - self._first[1] < DUPLICATE_SECONDS:
            return  # the same request delivered twice
        # a second signal while the stop is pending: give up waiting (e.g.
        # a job stuck in set-up) and take the signal's usual action
        self._restore()
        os.kill(os.getpid(), signum)

    def __enter__(self) -> "StopRequest":
        self._depth += 1
        if self._depth == 1 and threading.current_thread() is threading.main_thread():
            for s in STOP_SIGNALS:
                self._previous[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        self._depth -= 1
        if self._depth == 0:
            if self._ignore_after:  # straight from our handler to SIG_IGN: no default in between
                for s in self._previous:
                    signal.signal(s, signal.SIG_IGN)
                self._previous.clear()
            self._restore()

    def _restore(self) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)
        self._previous.clear()
