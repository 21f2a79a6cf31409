"""The one OSMesa context shared by the Mesa conformance tests and the benchmark scripts.

`OSMesaContext` is an off-screen OpenGL context drawing into an RGBA ``GL_FLOAT`` colour buffer of
``width`` × ``height`` pixels in this process's memory (Mesa's llvmpipe renders it on the CPU).
``PYOPENGL_PLATFORM=osmesa`` has to be set before PyOpenGL is first imported; this module sets it when it is
imported itself, so import it before anything imports ``OpenGL``. Scripts outside ``tests/`` put the
repository's ``tests/`` folder on ``sys.path`` and import ``helpers.osmesa``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

__all__ = ["FramebufferInfo", "MesaUnavailable", "OSMesaContext"]


class MesaUnavailable(RuntimeError):
    """OSMesa (or PyOpenGL's binding to it) cannot be loaded or cannot make a float context."""


@dataclass(frozen=True)
class FramebufferInfo:
    """What the context reports about itself."""

    renderer: str
    version: str
    red_bits: int
    component_type: int  # GL_FLOAT, GL_UNSIGNED_NORMALIZED, ...
    max_lights: int


class OSMesaContext:
    """One OSMesa context with an RGBA float colour buffer of ``width`` x ``height`` pixels.

    Raises
    ------
    MesaUnavailable
        Where PyOpenGL's OSMesa platform cannot be loaded, or the context cannot be created or made current.
    """

    def __init__(self, width: int = 128, height: int = 128) -> None:
        if os.environ.get("PYOPENGL_PLATFORM") != "osmesa":
            raise MesaUnavailable(
                f"PYOPENGL_PLATFORM is {os.environ.get('PYOPENGL_PLATFORM')!r}, not 'osmesa', "
                "so PyOpenGL is not bound to OSMesa"
            )
        try:
            from OpenGL import GL, arrays, osmesa
        except Exception as exc:  # ImportError, or PyOpenGL failing to load libOSMesa
            raise MesaUnavailable(f"PyOpenGL's OSMesa platform cannot be loaded: {exc!r}") from exc
        self.GL: Any = GL
        self._osmesa = osmesa
        self.width = int(width)
        self.height = int(height)
        try:
            ctx = osmesa.OSMesaCreateContextExt(osmesa.OSMESA_RGBA, 24, 0, 0, None)
        except Exception as exc:
            raise MesaUnavailable(f"OSMesaCreateContextExt failed: {exc!r}") from exc
        if not ctx:
            raise MesaUnavailable("OSMesaCreateContextExt returned no context")
        self._ctx = ctx
        self._buffer = arrays.GLfloatArray.zeros((self.height, self.width, 4))
        if not osmesa.OSMesaMakeCurrent(ctx, self._buffer, GL.GL_FLOAT, self.width, self.height):
            osmesa.OSMesaDestroyContext(ctx)
            self._ctx = None
            raise MesaUnavailable(f"OSMesaMakeCurrent with a {self.width}x{self.height} GL_FLOAT buffer failed")
        renderer = GL.glGetString(GL.GL_RENDERER)
        if not renderer:
            raise MesaUnavailable("glGetString(GL_RENDERER) returned nothing")
        component_type = int(GL.glGetFramebufferAttachmentParameteriv(
            GL.GL_FRAMEBUFFER, GL.GL_FRONT_LEFT, GL.GL_FRAMEBUFFER_ATTACHMENT_COMPONENT_TYPE))
        self.info = FramebufferInfo(
            renderer=renderer.decode(),
            version=GL.glGetString(GL.GL_VERSION).decode(),
            red_bits=int(GL.glGetIntegerv(GL.GL_RED_BITS)),
            component_type=component_type,
            max_lights=int(GL.glGetIntegerv(GL.GL_MAX_LIGHTS)),
        )
        self.check("context creation")

    def require_float32(self) -> None:
        """Raise `MesaUnavailable` (closing the context) unless the colour buffer is 32-bit float."""
        if self.info.component_type != self.GL.GL_FLOAT or self.info.red_bits != 32:
            self.close()
            raise MesaUnavailable(f"the framebuffer is not 32-bit float (component type "
                                  f"0x{self.info.component_type:04x}, {self.info.red_bits} red bits)")

    def make_current(self) -> None:
        """Make this context current (another context may have been made current since)."""
        GL = self.GL
        if not self._osmesa.OSMesaMakeCurrent(self._ctx, self._buffer, GL.GL_FLOAT, self.width, self.height):
            raise MesaUnavailable("OSMesaMakeCurrent failed")

    def close(self) -> None:
        """Destroy the context (again: nothing)."""
        if self._ctx is not None:
            self._osmesa.OSMesaDestroyContext(self._ctx)
            self._ctx = None

    def __enter__(self) -> OSMesaContext:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def check(self, where: str) -> None:
        """Raise RuntimeError if GL has recorded an error, naming ``where``."""
        error = self.GL.glGetError()
        if error != self.GL.GL_NO_ERROR:
            raise RuntimeError(f"GL error 0x{int(error):04x} after {where}")

    def clear(self, rgba: Sequence[float]) -> None:
        """Fill the colour buffer with ``rgba``."""
        GL = self.GL
        GL.glClearColor(*[float(v) for v in rgba])
        GL.glClear(GL.GL_COLOR_BUFFER_BIT)

    def read(self) -> np.ndarray:
        """Return the whole colour buffer, (height, width, 4) float32, row 0 at the bottom."""
        GL = self.GL
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        data = GL.glReadPixels(0, 0, self.width, self.height, GL.GL_RGBA, GL.GL_FLOAT)
        self.check("reading the framebuffer")
        return np.asarray(data, dtype=np.float32).reshape(self.height, self.width, 4).copy()
