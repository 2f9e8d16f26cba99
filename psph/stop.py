"""Stop requests by signal: what batch systems send before killing a job.

SIGTERM, SIGINT and SIGUSR1 only set a flag; the time loop polls it after
every step (agreeing over all ranks, so every rank stops after the same
step), writes a checkpoint and the output, and ends with exit code 4.  A
second signal before that takes the signal's usual action (Ctrl-C twice
aborts at once).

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
from types import FrameType

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1)


class StopRequest:
    """Context manager installing the stop handlers (main thread only;
    elsewhere, e.g. inside a test runner's worker thread, it does nothing).
    Re-entering an active instance is a no-op, so the CLI can cover the whole
    process (a signal during set-up or final output must not kill it) and the
    time loop the same instance."""

    def __init__(self) -> None:
        self.signal_name: str | None = None
        self._previous: dict[int, object] = {}
        self._depth = 0

    @property
    def requested(self) -> bool:
        return self.signal_name is not None

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signal_name is None:
            self.signal_name = signal.Signals(signum).name
            return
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
            self._restore()

    def _restore(self) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)
        self._previous.clear()
