"""Fixtures for the Mesa conformance tests.

The OSMesa context and the GL 2.1 transcription live in ``tests/helpers`` (``osmesa.py``, ``mesa.py``,
``gl21.py``), shared with the benchmark scripts. ``helpers.osmesa`` sets ``PYOPENGL_PLATFORM`` to OSMesa when
it is imported, which has to happen before PyOpenGL is first imported: here, at collection time.
"""

from __future__ import annotations

import os

import pytest

from helpers import mesa

REQUIRE_MESA = os.environ.get("PHONGLAB_REQUIRE_MESA") == "1"


@pytest.fixture(scope="session")
def gl() -> mesa.MesaContext:
    """The shared OSMesa float context; skips (or, with PHONGLAB_REQUIRE_MESA=1, fails) without one."""
    try:
        return mesa.context()
    except mesa.MesaUnavailable as exc:
        reason = f"Mesa conformance tests need OSMesa with a float framebuffer: {exc}"
        if REQUIRE_MESA:
            pytest.fail(f"{reason} (PHONGLAB_REQUIRE_MESA=1 forbids skipping)", pytrace=False)
        pytest.skip(reason)
