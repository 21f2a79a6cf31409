"""The slide model as a GLSL fragment shader on Mesa's llvmpipe, through OSMesa: the peer of the benchmark.

One full-screen triangle is drawn into a float framebuffer (OSMesa buffer of type ``GL_FLOAT``). Each
fragment fetches its sample's position p and normal n from two ``GL_RGB32F`` textures (``texelFetch`` of the
fragment's own texel, so fragment (x, y) shades G-buffer texel (x, y) exactly) and evaluates, for L point,
spot and directional lights passed as uniforms,

    colour = E + R_a·G + Σ_i att_i · spot_i · (R_a·I_a,i + f_i·(R_d·(n·d_i)·I_d,i + R_s·(r_i·v)^σ·I_s,i))

with v the unit vector towards the eye (local viewer), r_i = 2(n·d_i)n − d_i, f_i = [n·d_i > 0],
att_i = 1/(k_c + k_l‖p−l‖ + k_q‖p−l‖²) and spot_i = (−d_i·s)^τ inside the cone cos ≥ cos δ, 0 outside.
The products R ⊙ I are formed here from the light and material objects (not from phonglab's packed tables),
so the comparison checks phonglab's packing as well as its arithmetic.

The OSMesa context is the one the Mesa conformance tests use (``tests/helpers/osmesa.py``, which sets
``PYOPENGL_PLATFORM=osmesa`` on import; this module puts ``tests/`` on ``sys.path`` for it). Set
``LP_NUM_THREADS`` (llvmpipe's rasteriser threads) before this module is imported.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from helpers.osmesa import MesaUnavailable, OSMesaContext

__all__ = ["FRAGMENT_SHADER", "LIGHTING", "GlslPhong", "MesaUnavailable", "set_uniforms", "shaded_lights"]

VERTEX_SHADER = """#version 130
void main() {
    gl_Position = gl_Vertex;
}
"""

LIGHTING = """const int LIGHTS = %(lights)d;
uniform vec3 eye;                  // viewer position (local viewer)
uniform vec3 base;                 // E + R_a * (global ambient + ambient lights)
uniform float shininess;           // sigma
uniform vec4 light_position[LIGHTS];     // (l, 1) positional, (unit vector towards the light, 0) directional
uniform vec3 spot_direction[LIGHTS];     // unit spot axis s
uniform float spot_cos_cutoff[LIGHTS];   // cos(delta); < -1 means no cone
uniform float spot_exponent[LIGHTS];     // tau
uniform vec3 attenuation[LIGHTS];        // (k_c, k_l, k_q)
uniform vec3 ambient_product[LIGHTS];    // R_a * I_a
uniform vec3 diffuse_product[LIGHTS];    // R_d * I_d
uniform vec3 specular_product[LIGHTS];   // R_s * I_s

// The slide model at world point p with unit normal n.
vec3 slide_model(vec3 p, vec3 n) {
    vec3 v = normalize(eye - p);
    vec3 colour = base;
    for (int i = 0; i < LIGHTS; ++i) {
        vec3 d = light_position[i].xyz - light_position[i].w * p;
        float dist = length(d);
        d /= dist;
        vec3 k = attenuation[i];
        float scale = 1.0 / (k.x + (k.y + k.z * dist) * dist);
        if (spot_cos_cutoff[i] >= -1.0) {
            float cosine = -dot(d, spot_direction[i]);
            scale *= cosine >= spot_cos_cutoff[i] ? pow(max(cosine, 0.0), spot_exponent[i]) : 0.0;
        }
        vec3 term = ambient_product[i];
        float n_dot_d = dot(n, d);
        if (n_dot_d > 0.0) {
            vec3 r = 2.0 * n_dot_d * n - d;
            float r_dot_v = max(dot(r, v), 0.0);
            term += diffuse_product[i] * n_dot_d + specular_product[i] * pow(r_dot_v, shininess);
        }
        colour += scale * term;
    }
    return colour;
}
"""
"""The slide model as a GLSL function, ``vec3 slide_model(vec3 p, vec3 n)``, and its uniforms (`set_uniforms`);
``%(lights)d`` is the number of non-ambient lights."""

FRAGMENT_SHADER = """#version 130
""" + LIGHTING + """
uniform sampler2D points;          // GL_RGB32F: p, world units
uniform sampler2D normals;         // GL_RGB32F: n, any non-zero length

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec3 p = texelFetch(points, texel, 0).xyz;
    gl_FragColor = vec4(slide_model(p, normalize(texelFetch(normals, texel, 0).xyz)), 1.0);
}
"""


def _triple(values) -> tuple[float, float, float]:
    return tuple(float(v) for v in values)  # type: ignore[return-value]


def shaded_lights(lights: Sequence[object], model) -> tuple[list, np.ndarray]:
    """The non-ambient lights and the summed ambient colour (global + ambient lights) of the slide model.

    Raises ValueError for a model the shader does not implement (it is the slide model only).
    """
    from phonglab import AmbientLight

    if model.specular != "phong" or not model.local_viewer or model.two_sided or model.clamp != "none":
        raise ValueError("the GLSL peer implements the slide model only (phong, local viewer, one-sided, "
                         f"no clamp), got {model!r}")
    ambient = np.asarray(model.global_ambient, dtype=np.float64)
    for light in lights:
        if isinstance(light, AmbientLight):
            ambient = ambient + np.asarray(light.colour)
    return [light for light in lights if not isinstance(light, AmbientLight)], ambient


def _location(GL, program, name: str):
    location = GL.glGetUniformLocation(program, name)
    if location < 0:
        raise RuntimeError(f"uniform {name!r} is not active in the shader")
    return location


def set_uniforms(GL, program, shaded: Sequence[object], ambient, material, eye) -> None:
    """Set `LIGHTING`'s uniforms of the current ``program`` for one material (products R ⊙ I formed here)."""
    from phonglab import DirectionalLight, PointLight, SpotLight

    def uniform(name: str):
        return _location(GL, program, name)

    r_a, r_d, r_s = (np.asarray(getattr(material, name)) for name in ("ambient", "diffuse", "specular"))
    base = np.asarray(material.emission) + r_a * np.asarray(ambient)
    GL.glUniform3f(uniform("eye"), *_triple(eye))
    GL.glUniform3f(uniform("base"), *_triple(base))
    GL.glUniform1f(uniform("shininess"), float(material.shininess))
    for i, light in enumerate(shaded):
        if isinstance(light, DirectionalLight):
            position = (*(-c for c in light.direction), 0.0)
            attenuation, spot, cos_cutoff, exponent = (1.0, 0.0, 0.0), (0.0, 0.0, -1.0), -2.0, 0.0
        elif isinstance(light, (PointLight, SpotLight)):
            position = (*light.position, 1.0)
            attenuation = light.attenuation
            spot, cos_cutoff, exponent = (0.0, 0.0, -1.0), -2.0, 0.0
            if isinstance(light, SpotLight) and light.cutoff != 180.0:
                spot = light.direction
                cos_cutoff = math.cos(math.radians(light.cutoff))
                exponent = light.exponent
        else:
            raise TypeError(f"lights[{i}]: expected a light, got {light!r}")
        GL.glUniform4f(uniform(f"light_position[{i}]"), *(float(c) for c in position))
        GL.glUniform3f(uniform(f"spot_direction[{i}]"), *_triple(spot))
        GL.glUniform1f(uniform(f"spot_cos_cutoff[{i}]"), float(cos_cutoff))
        GL.glUniform1f(uniform(f"spot_exponent[{i}]"), float(exponent))
        GL.glUniform3f(uniform(f"attenuation[{i}]"), *_triple(attenuation))
        GL.glUniform3f(uniform(f"ambient_product[{i}]"), *_triple(r_a * np.asarray(light.ambient)))
        GL.glUniform3f(uniform(f"diffuse_product[{i}]"), *_triple(r_d * np.asarray(light.diffuse)))
        GL.glUniform3f(uniform(f"specular_product[{i}]"), *_triple(r_s * np.asarray(light.specular)))


class GlslPhong:
    """A P/N G-buffer shaded with the slide model's fragment shader.

    It draws into the shared OSMesa float context (`helpers.osmesa`) of ``width`` × ``height`` pixels.
    """

    def __init__(self, width: int, height: int) -> None:
        self._context = OSMesaContext(width, height)
        self._context.require_float32()
        GL = self.GL = self._context.GL
        self.width, self.height = self._context.width, self._context.height
        self.renderer, self.version = self._context.info.renderer, self._context.info.version
        # No clamp anywhere: the slide model is HDR, and GL_FIXED_ONLY already means "no clamp" for a float
        # buffer, but say so.
        for target in (GL.GL_CLAMP_VERTEX_COLOR, GL.GL_CLAMP_FRAGMENT_COLOR, GL.GL_CLAMP_READ_COLOR):
            GL.glClampColor(target, GL.GL_FALSE)
        for cap in (GL.GL_DEPTH_TEST, GL.GL_BLEND, GL.GL_DITHER, GL.GL_CULL_FACE, GL.GL_SCISSOR_TEST):
            GL.glDisable(cap)
        GL.glViewport(0, 0, self.width, self.height)
        self._textures = GL.glGenTextures(2)
        self._program = None
        self._lights = -1
        # One triangle covering the viewport (no diagonal seam through the picture).
        self._triangle = np.array([[-1.0, -1.0], [3.0, -1.0], [-1.0, 3.0]], dtype=np.float32)
        self._context.check("context creation")

    # -- plumbing ---------------------------------------------------------------------------------------------
    def close(self) -> None:
        self._context.close()

    def __enter__(self) -> GlslPhong:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _check(self, where: str) -> None:
        self._context.check(where)

    def _compile(self, lights: int) -> None:
        GL = self.GL
        from OpenGL.GL import shaders

        fragment = FRAGMENT_SHADER % {"lights": lights}
        program = shaders.compileProgram(
            shaders.compileShader(VERTEX_SHADER, GL.GL_VERTEX_SHADER),
            shaders.compileShader(fragment, GL.GL_FRAGMENT_SHADER),
            validate=False,
        )
        if self._program is not None:
            GL.glDeleteProgram(self._program)
        self._program, self._lights = program, lights
        GL.glUseProgram(program)
        GL.glUniform1i(GL.glGetUniformLocation(program, "points"), 0)
        GL.glUniform1i(GL.glGetUniformLocation(program, "normals"), 1)
        self._check("compiling the shader")

    # -- inputs -----------------------------------------------------------------------------------------------
    def set_gbuffer(self, points: np.ndarray, normals: np.ndarray) -> None:
        """Upload (height, width, 3) float32 positions and normals; texel row 0 is framebuffer row 0."""
        GL = self.GL
        shape = (self.height, self.width, 3)
        for unit, (name, array) in enumerate((("points", points), ("normals", normals))):
            if array.shape != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {array.shape}")
            data = np.ascontiguousarray(array, dtype=np.float32)
            GL.glActiveTexture(GL.GL_TEXTURE0 + unit)
            GL.glBindTexture(GL.GL_TEXTURE_2D, self._textures[unit])
            GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
            GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGB32F, self.width, self.height, 0, GL.GL_RGB,
                            GL.GL_FLOAT, data)
            for parameter in (GL.GL_TEXTURE_MIN_FILTER, GL.GL_TEXTURE_MAG_FILTER):
                GL.glTexParameteri(GL.GL_TEXTURE_2D, parameter, GL.GL_NEAREST)
            GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAX_LEVEL, 0)
        self._check("uploading the G-buffer")

    def set_lighting(self, lights: Sequence[object], material, model, eye=(0.0, 0.0, 0.0)) -> None:
        """Compile the shader for these lights and set its uniforms (slide model: Phong r·v, local viewer)."""
        shaded, ambient = shaded_lights(lights, model)
        if len(shaded) != self._lights:
            self._compile(len(shaded))
        self.GL.glUseProgram(self._program)
        set_uniforms(self.GL, self._program, shaded, ambient, material, eye)
        self._check("setting the uniforms")

    # -- drawing ----------------------------------------------------------------------------------------------
    def draw(self) -> None:
        """Shade every pixel once and wait until llvmpipe has finished (``glFinish``)."""
        GL = self.GL
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glVertexPointer(2, GL.GL_FLOAT, 0, self._triangle)
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, 3)
        GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
        GL.glFinish()

    def timed_draw(self) -> float:
        """Seconds for one `draw` (submission to ``glFinish`` returning)."""
        start = time.perf_counter()
        self.draw()
        return time.perf_counter() - start

    def read(self) -> np.ndarray:
        """The colour buffer as (height, width, 3) float32 (``glReadPixels`` with ``GL_FLOAT``)."""
        return self._context.read()[..., :3].copy()
