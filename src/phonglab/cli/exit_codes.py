"""The exit codes of every ``phonglab`` command: the one table.

It is a module of its own, imported by nothing but the command line and `phonglab.batch.BatchResult.exit_code`,
so that every command module (and `phonglab.cli.main`, which assembles them) can use it without an import
cycle.
"""

from __future__ import annotations

import enum

__all__ = ["ExitCode"]


class ExitCode(enum.IntEnum):
    """What a ``phonglab`` command's exit status means."""

    OK = 0
    """Success: every output written (``batch``: every job done)."""

    FAILURE = 1
    """Something failed while working: a batch job, the output folder, the cluster."""

    BAD_INPUT = 2
    """Bad input or usage (argparse uses 2 too): one line on stderr, nothing written."""

    INTERRUPTED = 130
    """Interrupted with Ctrl-C (128 + SIGINT); ``batch``: run the same command again to resume."""
