r"""The one progress reporter of the command line (``render``, ``compare`` and ``batch``).

On a terminal it draws a bar in place (``\r``, the line erased first) and prints notes, such as a failed
job, on lines of their own above it; on anything else it draws no bar, and `Progress.job` writes one plain line
per finished job instead, so logs stay readable. Quiet, it writes nothing.
"""

from __future__ import annotations

import math
import time
from typing import TextIO

__all__ = ["Progress", "clock"]

_BAR_WIDTH = 30
"""Characters between the bar's brackets."""

_ERASE = "\r\x1b[K"
"""Back to the start of the line and erase it (ANSI)."""


def clock(seconds: float) -> str:
    """A duration as ``m:ss``, or ``h:mm:ss`` from an hour on (rounded up to whole seconds)."""
    whole = int(math.ceil(seconds))
    hours, rest = divmod(whole, 3600)
    return f"{hours}:{rest // 60:02d}:{rest % 60:02d}" if hours else f"{rest // 60}:{rest % 60:02d}"


class Progress:
    """Progress of one command on a text stream (the command line passes ``sys.stderr``).

    Parameters
    ----------
    stream
        Where to write; the bar is drawn only if ``stream.isatty()``.
    label
        Text in front of the bar (``"rendering 640×360"``).
    quiet
        Write nothing at all.
    delay
        Seconds after construction before the bar is first drawn, so that quick work shows none.

    Notes
    -----
    Called as ``progress(done, total)`` it is the render callback of `phonglab.render.render`: the bar and the
    percentage done. `job` reports the jobs of a batch.
    """

    def __init__(self, stream: TextIO, *, label: str = "", quiet: bool = False, delay: float = 0.0) -> None:
        self.stream = stream
        self.label = label
        self.quiet = quiet
        self.delay = delay
        self.bar = not quiet and stream.isatty()
        self.start = time.perf_counter()
        self.failed = 0

    def elapsed(self) -> float:
        """Seconds since construction."""
        return time.perf_counter() - self.start

    def __call__(self, done: int, total: int) -> None:
        """Show that ``done`` of ``total`` units of work are done (as a percentage after the bar)."""
        self.draw(done, total, f"{100 * done // max(total, 1):3d}%")

    def job(self, done: int, total: int, name: str, *, error: str | None = None, seconds: float = 0.0) -> None:
        """Report a finished job: ``done`` of ``total`` are finished, this one is ``name``.

        Parameters
        ----------
        done, total
            Jobs finished so far (this one included) and jobs to run.
        name
            The job's name.
        error
            Why it failed, or None if it succeeded.
        seconds
            Its wall time (shown on the plain lines).
        """
        self.failed += error is not None
        eta = clock(self.elapsed() / done * (total - done))
        if not self.bar:
            status = "ok" if error is None else f"failed: {error}"
            self.note(f"phonglab: [{done}/{total}] {name} {status} ({seconds:.1f} s, ETA {eta})")
            return
        if error is not None:
            self.note(f"phonglab: job {name} failed: {error}")
        failed = f", {self.failed} failed" if self.failed else ""
        rate = done / max(self.elapsed(), 1e-9)
        self.draw(done, total, f"{done}/{total} jobs{failed}, {rate:.2f} jobs/s, ETA {eta}")

    def note(self, line: str) -> None:
        """Write ``line`` on a line of its own (above the bar on a terminal)."""
        if self.quiet:
            return
        self.stream.write((_ERASE if self.bar else "") + line + "\n")
        self.stream.flush()

    def draw(self, done: int, total: int, text: str) -> None:
        """Draw the bar for ``done`` of ``total`` with ``text`` after it; the last one ends the line.

        Only on a terminal, and only once ``delay`` seconds have passed.
        """
        if not self.bar or self.elapsed() < self.delay:
            return
        filled = _BAR_WIDTH * done // max(total, 1)
        label = f"{self.label} " if self.label else ""
        self.stream.write(f"{_ERASE}{label}[{'#' * filled}{'.' * (_BAR_WIDTH - filled)}] {text}")
        if done == total:
            self.stream.write("\n")
        self.stream.flush()
