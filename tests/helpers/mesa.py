"""Mesa's fixed-function lighting through OSMesa, as an independent peer for phonglab.

The harness draws one tiny flat-shaded triangle per sample into an RGBA float
framebuffer and reads the whole framebuffer back once per batch.

How a sample reaches its pixel
------------------------------
The modelview matrix is the identity, so light positions, spot directions,
vertices and normals are all given in eye coordinates, and the lighting Mesa
computes uses exactly the eye-space point ``p_i`` the caller asked for.  The
raster position comes from the projection matrix alone, so before each sample
the projection is set to an affine matrix that moves ``p_i`` onto a point just
inside its own pixel ``i`` (and flattens z to 0).  The triangle's last vertex
(the provoking vertex, whose colour flat shading uses) is ``p_i`` with normal
``n_i``; the other two vertices are offset by fractions of a pixel in eye x/y so
that the triangle covers pixel ``i``'s centre and no other, counter-clockwise in
window space for a front-facing sample and clockwise for a back-facing one.

Everything GL does after lighting still happens: the vertex colour clamp
(``GL_CLAMP_VERTEX_COLOR``), the colour sum of primary and secondary colour
with ``GL_SEPARATE_SPECULAR_COLOR``, and the fragment colour clamp.  The three
clamps are always set explicitly, because ``GL_FIXED_ONLY`` (the default for
fragment and read colour) means *no* clamp with a float framebuffer.

The material diffuse alpha is set to 0.25 on the front and 0.75 on the back, so
the alpha read back tells which side's colour GL chose for each sample.
"""

from __future__ import annotations

import atexit
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from helpers.osmesa import MesaUnavailable, OSMesaContext

__all__ = ["MesaContext", "MesaUnavailable", "context", "light_parameters", "material_parameters", "mesa_shade"]

FRONT_ALPHA = 0.25
BACK_ALPHA = 0.75
CLEAR_ALPHA = 0.0

#: GL 2.1 defaults of a light source other than GL_LIGHT0 (Table 6.14).
LIGHT_DEFAULTS: dict[str, Any] = {
    "position": (0.0, 0.0, 1.0, 0.0),
    "spot_direction": (0.0, 0.0, -1.0),
    "spot_exponent": 0.0,
    "spot_cutoff": 180.0,
    "constant_attenuation": 1.0,
    "linear_attenuation": 0.0,
    "quadratic_attenuation": 0.0,
    "ambient": (0.0, 0.0, 0.0),
    "diffuse": (0.0, 0.0, 0.0),
    "specular": (0.0, 0.0, 0.0),
}
#: GL_LIGHT0 differs: diffuse and specular default to white.
LIGHT0_DEFAULTS: dict[str, Any] = {**LIGHT_DEFAULTS, "diffuse": (1.0, 1.0, 1.0), "specular": (1.0, 1.0, 1.0)}

#: GL 2.1 material defaults (Table 6.13).
MATERIAL_DEFAULTS: dict[str, Any] = {
    "ambient": (0.2, 0.2, 0.2),
    "diffuse": (0.8, 0.8, 0.8),
    "specular": (0.0, 0.0, 0.0),
    "emission": (0.0, 0.0, 0.0),
    "shininess": 0.0,
}

LIGHT_KEYS = frozenset(LIGHT_DEFAULTS)
MATERIAL_KEYS = frozenset(MATERIAL_DEFAULTS)


def light_parameters(light: Mapping[str, Any], index: int) -> dict[str, Any]:
    """Complete a light dict with the GL defaults of ``GL_LIGHT<index>``."""
    unknown = set(light) - LIGHT_KEYS
    if unknown:
        raise ValueError(f"unknown light parameter(s) {sorted(unknown)}")
    defaults = LIGHT0_DEFAULTS if index == 0 else LIGHT_DEFAULTS
    return {**defaults, **light}


def material_parameters(material: Mapping[str, Any] | None) -> dict[str, Any]:
    """Complete a material dict with the GL defaults."""
    material = dict(material or {})
    unknown = set(material) - MATERIAL_KEYS
    if unknown:
        raise ValueError(f"unknown material parameter(s) {sorted(unknown)}")
    return {**MATERIAL_DEFAULTS, **material}


def _rgba(colour: Sequence[float], alpha: float = 1.0) -> tuple[float, float, float, float]:
    c = tuple(float(v) for v in colour)
    if len(c) == 3:
        return (*c, alpha)
    if len(c) == 4:
        return c  # type: ignore[return-value]
    raise ValueError(f"a colour has 3 or 4 components, not {len(c)}: {colour!r}")


class MesaContext(OSMesaContext):
    """The shared OSMesa float context (`helpers.osmesa`) with the fixed-function lighting harness."""

    def set_clamp(self, clamp: bool) -> None:
        """Set the vertex, fragment and read colour clamps all on or all off."""
        GL = self.GL
        value = GL.GL_TRUE if clamp else GL.GL_FALSE
        GL.glClampColor(GL.GL_CLAMP_VERTEX_COLOR, value)
        GL.glClampColor(GL.GL_CLAMP_FRAGMENT_COLOR, value)
        GL.glClampColor(GL.GL_CLAMP_READ_COLOR, value)

    def _fixed_state(self) -> None:
        GL = self.GL
        for cap in (
            GL.GL_DEPTH_TEST, GL.GL_STENCIL_TEST, GL.GL_DITHER, GL.GL_BLEND, GL.GL_FOG,
            GL.GL_TEXTURE_1D, GL.GL_TEXTURE_2D, GL.GL_CULL_FACE, GL.GL_ALPHA_TEST,
            GL.GL_COLOR_MATERIAL, GL.GL_SCISSOR_TEST, GL.GL_POLYGON_SMOOTH, GL.GL_POINT_SMOOTH,
            GL.GL_RESCALE_NORMAL, GL.GL_COLOR_SUM,
        ):
            GL.glDisable(cap)
        GL.glEnable(GL.GL_NORMALIZE)
        GL.glViewport(0, 0, self.width, self.height)
        GL.glShadeModel(GL.GL_FLAT)
        GL.glProvokingVertex(GL.GL_LAST_VERTEX_CONVENTION)
        GL.glFrontFace(GL.GL_CCW)
        GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_FILL)
        GL.glPointSize(1.0)
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glLoadIdentity()
        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadIdentity()

    # -- lighting state ---------------------------------------------------------------------------
    def set_lighting(
        self,
        lights: Sequence[Mapping[str, Any]],
        material: Mapping[str, Any] | None,
        back_material: Mapping[str, Any] | None,
        global_ambient: Sequence[float],
        local_viewer: bool,
        two_sided: bool,
        separate_specular: bool,
    ) -> None:
        GL = self.GL
        if len(lights) > self.info.max_lights:
            raise ValueError(f"{len(lights)} lights, Mesa offers {self.info.max_lights}")
        # Light positions and spot directions are transformed by the modelview matrix current
        # when they are specified: keep it the identity, so they are eye coordinates.
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glLoadIdentity()
        GL.glEnable(GL.GL_LIGHTING)
        GL.glLightModelfv(GL.GL_LIGHT_MODEL_AMBIENT, _rgba(global_ambient))
        GL.glLightModeli(GL.GL_LIGHT_MODEL_LOCAL_VIEWER, GL.GL_TRUE if local_viewer else GL.GL_FALSE)
        GL.glLightModeli(GL.GL_LIGHT_MODEL_TWO_SIDE, GL.GL_TRUE if two_sided else GL.GL_FALSE)
        GL.glLightModeli(
            GL.GL_LIGHT_MODEL_COLOR_CONTROL,
            GL.GL_SEPARATE_SPECULAR_COLOR if separate_specular else GL.GL_SINGLE_COLOR,
        )
        front = material_parameters(material)
        back = material_parameters(back_material if back_material is not None else material)
        for face, mat, alpha in ((GL.GL_FRONT, front, FRONT_ALPHA), (GL.GL_BACK, back, BACK_ALPHA)):
            GL.glMaterialfv(face, GL.GL_AMBIENT, _rgba(mat["ambient"]))
            GL.glMaterialfv(face, GL.GL_DIFFUSE, _rgba(mat["diffuse"][:3], alpha))
            GL.glMaterialfv(face, GL.GL_SPECULAR, _rgba(mat["specular"]))
            GL.glMaterialfv(face, GL.GL_EMISSION, _rgba(mat["emission"]))
            GL.glMaterialf(face, GL.GL_SHININESS, float(mat["shininess"]))
        for i in range(self.info.max_lights):
            gl_light = GL.GL_LIGHT0 + i
            if i >= len(lights):
                GL.glDisable(gl_light)
                continue
            p = light_parameters(lights[i], i)
            GL.glEnable(gl_light)
            GL.glLightfv(gl_light, GL.GL_AMBIENT, _rgba(p["ambient"]))
            GL.glLightfv(gl_light, GL.GL_DIFFUSE, _rgba(p["diffuse"]))
            GL.glLightfv(gl_light, GL.GL_SPECULAR, _rgba(p["specular"]))
            position = tuple(float(v) for v in p["position"])
            if len(position) != 4:
                raise ValueError(f"a GL light position has 4 components (x, y, z, w): {position!r}")
            GL.glLightfv(gl_light, GL.GL_POSITION, position)
            GL.glLightfv(gl_light, GL.GL_SPOT_DIRECTION, tuple(float(v) for v in p["spot_direction"]))
            GL.glLightf(gl_light, GL.GL_SPOT_EXPONENT, float(p["spot_exponent"]))
            GL.glLightf(gl_light, GL.GL_SPOT_CUTOFF, float(p["spot_cutoff"]))
            GL.glLightf(gl_light, GL.GL_CONSTANT_ATTENUATION, float(p["constant_attenuation"]))
            GL.glLightf(gl_light, GL.GL_LINEAR_ATTENUATION, float(p["linear_attenuation"]))
            GL.glLightf(gl_light, GL.GL_QUADRATIC_ATTENUATION, float(p["quadratic_attenuation"]))
        self.check("setting the lighting state")

    # -- drawing ----------------------------------------------------------------------------------
    def draw_samples(
        self, points: np.ndarray, normals: np.ndarray, back_facing: np.ndarray, primitive: str = "triangle"
    ) -> np.ndarray:
        """Draw one sample per pixel and return their RGBA, (N, 4) float32.

        ``primitive`` is "triangle" (the default; any facing) or "point" (front-facing only).
        """
        GL = self.GL
        n = len(points)
        capacity = self.width * self.height
        if n > capacity:
            raise ValueError(f"{n} samples do not fit in {capacity} pixels")
        if primitive not in ("triangle", "point"):
            raise ValueError(f"primitive is 'triangle' or 'point', not {primitive!r}")
        if primitive == "point" and np.any(back_facing):
            raise ValueError("points are always front-facing")
        idx = np.arange(n)
        px, py = idx % self.width, idx // self.width
        # The provoking vertex sits 0.3 px up and right of the pixel centre; the other two
        # vertices 0.7 px left of it and 0.7 px below it, so the pixel centre is strictly inside.
        if primitive == "triangle":
            anchor = (0.3, 0.3)
            offsets_front = np.array([[-0.7, 0.0], [0.0, -0.7], [0.0, 0.0]])  # counter-clockwise
            offsets_back = offsets_front[[1, 0, 2]]  # clockwise
            verts_per = 3
        else:
            anchor = (0.0, 0.0)
            offsets_front = offsets_back = np.zeros((1, 2))
            verts_per = 1
        ndc_x = 2.0 * (px + 0.5 + anchor[0]) / self.width - 1.0
        ndc_y = 2.0 * (py + 0.5 + anchor[1]) / self.height - 1.0
        pts = np.asarray(points, dtype=np.float64)
        # Projection: clip = (x + tx, y + ty, 0, 1); one eye unit is half the viewport.
        mats = np.zeros((n, 4, 4), dtype=np.float32)  # row-major M; GL wants column-major = M.T
        mats[:, 0, 0] = 1.0
        mats[:, 1, 1] = 1.0
        mats[:, 3, 3] = 1.0
        mats[:, 0, 3] = ndc_x - pts[:, 0]
        mats[:, 1, 3] = ndc_y - pts[:, 1]
        mats_gl = np.ascontiguousarray(mats.transpose(0, 2, 1))
        offsets = np.where(np.asarray(back_facing, bool)[:, None, None], offsets_back, offsets_front)
        verts = np.repeat(pts[:, None, :], verts_per, axis=1)
        verts[:, :, 0] += offsets[:, :, 0] * (2.0 / self.width)
        verts[:, :, 1] += offsets[:, :, 1] * (2.0 / self.height)
        verts = np.ascontiguousarray(verts.reshape(-1, 3), dtype=np.float32)
        norms = np.ascontiguousarray(
            np.repeat(np.asarray(normals, dtype=np.float32)[:, None, :], verts_per, axis=1).reshape(-1, 3)
        )
        mode = GL.GL_TRIANGLES if primitive == "triangle" else GL.GL_POINTS
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
        try:
            GL.glVertexPointer(3, GL.GL_FLOAT, 0, verts)
            GL.glNormalPointer(GL.GL_FLOAT, 0, norms)
            GL.glMatrixMode(GL.GL_PROJECTION)
            load, draw = GL.glLoadMatrixf, GL.glDrawArrays
            for i in range(n):
                load(mats_gl[i])
                draw(mode, verts_per * i, verts_per)
            self.check("drawing the samples")
            image = self.read()
        finally:
            GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
            GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
        return image[py, px]

    def shade(
        self,
        points: np.ndarray,
        normals: np.ndarray,
        lights: Sequence[Mapping[str, Any]],
        material: Mapping[str, Any] | None = None,
        back_material: Mapping[str, Any] | None = None,
        *,
        global_ambient: Sequence[float] = (0.2, 0.2, 0.2),
        local_viewer: bool = False,
        two_sided: bool = False,
        separate_specular: bool = False,
        clamp: bool = True,
        back_facing: np.ndarray | None = None,
        primitive: str = "triangle",
        return_alpha: bool = False,
    ) -> np.ndarray:
        """Mesa's lit colour of each sample: (N, 3) float32 (or (N, 4) with ``return_alpha``).

        Parameters
        ----------
        points, normals : (N, 3) eye-space positions and normals (normals need not be unit).
        lights : up to 8 dicts of glLight parameters (keys of ``LIGHT_DEFAULTS``); missing keys take
            the GL defaults of that light's index (GL_LIGHT0's diffuse and specular are white).
        material, back_material : dicts of glMaterial parameters (keys of ``MATERIAL_DEFAULTS``);
            ``back_material`` defaults to ``material``.
        clamp : vertex, fragment and read colour clamps all on (True) or all off (False).
        back_facing : (N,) bool, draw those samples as clockwise (back-facing) triangles.
        """
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        if points.shape != normals.shape:
            raise ValueError(f"points {points.shape} and normals {normals.shape} differ in shape")
        n = len(points)
        if back_facing is None:
            back_facing = np.zeros(n, bool)
        back_facing = np.broadcast_to(np.asarray(back_facing, bool), (n,))
        self.make_current()
        self._fixed_state()
        self.set_clamp(clamp)
        self.set_lighting(lights, material, back_material, global_ambient, local_viewer, two_sided,
                          separate_specular)
        out = np.empty((n, 4), np.float32)
        capacity = self.width * self.height
        for start in range(0, n, capacity):
            stop = min(n, start + capacity)
            self.clear((0.0, 0.0, 0.0, CLEAR_ALPHA))
            out[start:stop] = self.draw_samples(points[start:stop], normals[start:stop],
                                                back_facing[start:stop], primitive)
        expected_alpha = np.where(back_facing & two_sided, BACK_ALPHA, FRONT_ALPHA).astype(np.float32)
        missing = out[:, 3] == CLEAR_ALPHA
        if np.any(missing):
            raise RuntimeError(f"{int(missing.sum())} sample(s) drew no pixel, e.g. index {int(np.argmax(missing))}")
        wrong_side = out[:, 3] != expected_alpha
        if np.any(wrong_side):
            raise RuntimeError(
                f"{int(wrong_side.sum())} sample(s) were lit with the other side's material, "
                f"e.g. index {int(np.argmax(wrong_side))}"
            )
        return out if return_alpha else out[:, :3].copy()


_CONTEXT: MesaContext | None = None


def context() -> MesaContext:
    """The process's shared OSMesa context (created on first use); raises MesaUnavailable."""
    global _CONTEXT
    if _CONTEXT is None:
        _CONTEXT = MesaContext()
        atexit.register(_CONTEXT.close)
    return _CONTEXT


def mesa_shade(points, normals, lights, material=None, back_material=None, **kwargs) -> np.ndarray:
    """``MesaContext.shade`` on the shared context; see there."""
    return context().shade(points, normals, lights, material, back_material, **kwargs)
