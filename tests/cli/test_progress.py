"""phonglab.cli.progress: the one reporter, as a terminal bar and as plain lines."""

from __future__ import annotations

import io

import pytest

from phonglab.cli.progress import Progress, clock


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_plain_lines_one_per_job_with_failures():
    plain = io.StringIO()
    progress = Progress(plain)
    progress.job(1, 4, "a", seconds=1.0)
    progress.job(2, 4, "b", error="ValueError: x", seconds=0.25)
    lines = plain.getvalue().splitlines()
    assert lines[0].startswith("phonglab: [1/4] a ok (1.0 s, ETA ") and "\r" not in plain.getvalue()
    assert lines[1].startswith("phonglab: [2/4] b failed: ValueError: x (0.2 s, ETA ")
    assert len(lines) == 2 and progress.failed == 1


def test_terminal_bar_with_failures_above_it():
    terminal = _Terminal()
    bar = Progress(terminal)
    bar.job(1, 2, "a")
    bar.job(2, 2, "b", error="ValueError: x")
    text = terminal.getvalue()
    assert text.startswith("\r\x1b[K[###############...............] 1/2 jobs, ") and "jobs/s, ETA " in text
    assert "\r\x1b[Kphonglab: job b failed: ValueError: x\n\r\x1b[K[##############################] 2/2 jobs, " \
           "1 failed, " in text
    assert text.endswith("\n") and text.count("\n") == 2


def test_render_bar_shows_the_percentage_and_ends_the_line():
    terminal = _Terminal()
    progress = Progress(terminal, label="rendering 4×2")
    progress(1, 4)
    progress(4, 4)
    assert terminal.getvalue() == ("\r\x1b[Krendering 4×2 [#######.......................]  25%"
                                   "\r\x1b[Krendering 4×2 [##############################] 100%\n")


def test_no_bar_off_a_terminal_before_the_delay_or_when_quiet():
    plain, early, quiet = io.StringIO(), _Terminal(), _Terminal()
    Progress(plain)(1, 2)
    Progress(early, delay=60)(1, 2)
    silent = Progress(quiet, quiet=True)
    silent(1, 1)
    silent.job(1, 1, "a", error="x")
    silent.note("a note")
    assert plain.getvalue() == early.getvalue() == quiet.getvalue() == ""


@pytest.mark.parametrize(("seconds", "text"), [(0, "0:00"), (0.2, "0:01"), (59.5, "1:00"), (61, "1:01"),
                                               (3600, "1:00:00"), (3725, "1:02:05")])
def test_clock(seconds, text):
    assert clock(seconds) == text
