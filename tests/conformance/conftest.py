"""Fixtures for the Mesa conformance tests.

``PYOPENGL_PLATFORM`` has to name OSMesa before PyOpenGL is first imported, so it is set here, at
collection time.  The helper modules of this folder (``mesa.py``, ``gl21.py``) are made importable by
putting the folder first on ``sys.path``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import pytest  # noqa: E402

import mesa  # noqa: E402

REQUIRE_MESA = os.environ.get("PHONGLAB_REQUIRE_MESA") == "1"


@pytest.fixture(scope="session")
def gl() -> "mesa.MesaContext":
    """The shared OSMesa float context; skips (or, with PHONGLAB_REQUIRE_MESA=1, fails) without one."""
    try:
        return mesa.context()
    except mesa.MesaUnavailable as exc:
        reason = f"Mesa conformance tests need OSMesa with a float framebuffer: {exc}"
        if REQUIRE_MESA:
            pytest.fail(f"{reason} (PHONGLAB_REQUIRE_MESA=1 forbids skipping)", pytrace=False)
        pytest.skip(reason)
