"""Headless Chromium from the command line: screenshots and the DOM of a local page, and its console lines.

The browser is Debian's ``chromium`` (``--headless=new``), run once per call with a fresh profile folder,
no GPU, an sRGB output profile and a device scale factor of 1, so that a screenshot's pixels are the
page's CSS pixels and its sRGB values unchanged. ``--virtual-time-budget`` lets the page's pending work
(image decodes) finish before the screenshot or the DOM dump; a wall-clock timeout bounds each run.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

__all__ = ["Chromium", "chromium_or_skip"]

#: Wall-clock limit of one browser run, seconds.
TIMEOUT_S = 60
#: Virtual time the page gets before the screenshot or dump, milliseconds.
VIRTUAL_TIME_MS = 10_000
#: A console message (or an uncaught exception) in Chromium's stderr log.
_CONSOLE = re.compile(r":CONSOLE[:(].*")


class Chromium:
    """One headless Chromium executable.

    Parameters
    ----------
    executable : str
        Path of ``chromium``.
    """

    def __init__(self, executable: str) -> None:
        self.executable = executable

    def _run(self, url: str, *flags: str) -> subprocess.CompletedProcess[bytes]:
        with tempfile.TemporaryDirectory(prefix="phonglab-chromium-") as profile:
            command = [self.executable, "--headless=new", "--no-sandbox", "--disable-gpu",
                       "--force-color-profile=srgb", "--force-device-scale-factor=1", "--hide-scrollbars",
                       "--no-first-run", "--disable-extensions", f"--user-data-dir={profile}",
                       f"--virtual-time-budget={VIRTUAL_TIME_MS}", "--enable-logging=stderr", "--v=0",
                       *flags, url]
            return subprocess.run(command, capture_output=True, timeout=TIMEOUT_S, check=True)

    def screenshot(self, page: Path, fragment: str, size: tuple[int, int] = (900, 600)) -> np.ndarray:
        """The window's pixels showing ``page#fragment``: (height, width, 3) uint8 sRGB, row 0 at the top."""
        from PIL import Image

        with tempfile.TemporaryDirectory(prefix="phonglab-shot-") as folder:
            shot = Path(folder) / "shot.png"
            self._run(f"{page.resolve().as_uri()}#{fragment}", f"--window-size={size[0]},{size[1]}",
                      f"--screenshot={shot}")
            with Image.open(shot) as image:
                return np.asarray(image.convert("RGB"), dtype=np.uint8)

    def dump_dom(self, page: Path, fragment: str) -> tuple[str, list[str]]:
        """The DOM of ``page#fragment`` after its scripts ran, and the console lines it logged."""
        done = self._run(f"{page.resolve().as_uri()}#{fragment}", "--dump-dom")
        console = _CONSOLE.findall(done.stderr.decode("utf-8", "replace"))
        return done.stdout.decode("utf-8"), console


def chromium_or_skip() -> Chromium:
    """The headless browser; skips without ``chromium`` (fails instead with ``PHONGLAB_REQUIRE_CHROMIUM=1``)."""
    executable = shutil.which("chromium") or shutil.which("chromium-browser")
    if executable is None:
        reason = "chromium is not installed (Debian: apt-get install chromium)"
        if os.environ.get("PHONGLAB_REQUIRE_CHROMIUM") == "1":
            pytest.fail(f"{reason}; PHONGLAB_REQUIRE_CHROMIUM=1 forbids skipping", pytrace=False)
        pytest.skip(reason)
    return Chromium(executable)
