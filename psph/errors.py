"""Exceptions of psph.

Every error a user can cause or meet is a subclass of :class:`PsphError`; each
carries the process exit code the CLI uses for it (DESIGN section 8):
0 done, 2 bad input, 3 blow-up detected, 4 stopped by a signal, and 1 for
any other psph error (e.g. an output file that cannot be written).
"""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager


class PsphError(Exception):
    """Base class of all psph errors."""

    exit_code: int = 1


class ConfigError(PsphError):
    """A case file, a ``--set`` override or a CLI option is invalid."""

    exit_code = 2


class DecompositionError(PsphError):
    """The domain cannot be split over the requested number of ranks."""

    exit_code = 2


class MigrationError(PsphError):
    """A particle moved further than one strip in one step."""

    exit_code = 3


class BlowUpError(PsphError):
    """The simulation became unphysical (NaN, runaway density, particle lost)."""

    exit_code = 3


class LaunchError(PsphError):
    """The processes were started in a way psph cannot run in (MPI's world
    is not the one the launcher started)."""

    exit_code = 1


class OutputError(PsphError):
    """The result file cannot be written or read as expected."""

    exit_code = 1


class StopRequested(PsphError):
    """The run was stopped by a signal after writing a checkpoint."""

    exit_code = 4


@contextmanager
def restart_input(what: str) -> Iterator[None]:
    """Report an :class:`OutputError` met while reading a restart's input
    (a damaged or foreign checkpoint or result file) as the bad input it
    is: a :class:`ConfigError` (exit 2) prefixed with ``what``."""
    try:
        yield
    except OutputError as exc:
        raise ConfigError(f"{what}: {exc}") from None
