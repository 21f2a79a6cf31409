"""The rasterising peer: a phonglab scene drawn by Mesa llvmpipe with the slide model per fragment.

What a user would pick instead of phonglab for the default scene: OpenGL through OSMesa (the float context of
``tests/helpers/osmesa.py``), every object drawn into an RGBA32F framebuffer object of n·width × n·height
pixels (n = ``render.samples``), shaded per fragment by `_glsl_phong.LIGHTING` (the same GLSL function the
shading benchmark times), then resolved to width × height by a second pass that averages each n × n block.
The pixel centres of the large framebuffer are phonglab's stratified sub-pixel positions (cell centres of an
n × n grid), so it is the same picture: RGB premultiplied by coverage (cleared to 0), alpha the coverage.

- Meshes, boxes and rectangular planes are drawn as their triangles (world-space vertices and normals as
  phonglab's tracer builds them: vertex normals interpolated for a smooth mesh, the face normal otherwise),
  the position and normal interpolated perspective-correctly and the normal renormalised per fragment.
- Spheres (ellipsoids under a non-uniform scale) are drawn as a circumscribed latitude–longitude polyhedron;
  each fragment intersects its own eye ray with the exact sphere in object space (starting from the proxy
  point, which is well conditioned), discards a miss and writes the hit's depth, so positions and normals
  are those of the analytic sphere, not of facets.

Run as a script it is the peer *process*: read the scene (phonglab's loader), load the mesh, compile the
shaders, render, and write the EXR (R, G, B, A) and the 8-bit sRGB PNG with phonglab's file writers
(`write_files`; numba is never imported)::

    python scripts/_raster_peer.py [SCENE] [--width W] [--height H] -o OUTDIR
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _glsl_phong import LIGHTING, set_uniforms, shaded_lights
from helpers.osmesa import MesaUnavailable, OSMesaContext

__all__ = ["MesaUnavailable", "RasterPeer", "agreement"]

SPHERE_SEGMENTS = (96, 48)
"""Longitude and latitude segments of a sphere's proxy polyhedron (only its coverage; shading is exact)."""

_TRIANGLES_VERTEX = """#version 130
uniform mat4 view_projection;
in vec3 position;                  // world
in vec3 normal;                    // world, unit
out vec3 p;
out vec3 n;
void main() {
    p = position;
    n = normal;
    gl_Position = view_projection * vec4(position, 1.0);
}
"""

_TRIANGLES_FRAGMENT = """#version 130
""" + LIGHTING + """
in vec3 p;
in vec3 n;
void main() {
    gl_FragColor = vec4(slide_model(p, normalize(n)), 1.0);
}
"""

_SPHERE_VERTEX = """#version 130
uniform mat4 view_projection;
uniform mat4 world_from_object;
in vec3 position;                  // object space, on the proxy
out vec3 q;
void main() {
    q = position;
    gl_Position = view_projection * (world_from_object * vec4(position, 1.0));
}
"""

_SPHERE_FRAGMENT = """#version 130
""" + LIGHTING + """
uniform mat4 view_projection;
uniform mat4 world_from_object;
uniform mat3 normal_matrix;        // inverse transpose of world_from_object's linear part
uniform vec3 eye_object;           // the camera position in object space
uniform vec3 centre;
uniform float radius;
in vec3 q;
void main() {
    vec3 d = q - eye_object;       // the eye ray through this fragment, object space
    vec3 o = q - centre;
    float b = dot(d, o);
    float c = dot(o, o) - radius * radius;
    float disc = b * b - dot(d, d) * c;
    if (disc < 0.0 || -b + sqrt(disc) <= 0.0) discard;
    vec3 hit = q + (c / (-b + sqrt(disc))) * d;   // the nearer root, from the proxy point
    vec3 world = (world_from_object * vec4(hit, 1.0)).xyz;
    vec4 clip = view_projection * vec4(world, 1.0);
    gl_FragDepth = 0.5 * clip.z / clip.w + 0.5;
    gl_FragColor = vec4(slide_model(world, normalize(normal_matrix * (hit - centre))), 1.0);
}
"""

_RESOLVE_VERTEX = """#version 130
void main() {
    gl_Position = gl_Vertex;
}
"""

_RESOLVE_FRAGMENT = """#version 130
uniform sampler2D samples;         // n·W × n·H, RGBA32F
uniform int n;
void main() {
    ivec2 corner = ivec2(gl_FragCoord.xy) * n;
    vec4 sum = vec4(0.0);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            sum += texelFetch(samples, corner + ivec2(i, j), 0);
    gl_FragColor = sum / float(n * n);
}
"""


def _perspective(camera, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL's projection matrix (gluPerspective) for the camera's vertical field of view."""
    f = 1.0 / math.tan(math.radians(camera.fov) / 2.0)
    return np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]])


def _sphere_proxy(centre, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Object-space vertices (V, 3) and counter-clockwise outward triangles (F, 3) enclosing the sphere."""
    slices, stacks = SPHERE_SEGMENTS
    # every face lies outside the sphere: its vertices are pushed out by 1 / (cos(π/slices)·cos(π/(2·stacks)))
    grow = 1.02 / (math.cos(math.pi / slices) * math.cos(math.pi / (2 * stacks)))
    theta = np.linspace(0.0, math.pi, stacks + 1)[:, None]
    phi = np.linspace(0.0, 2 * math.pi, slices + 1)[None, :]
    unit = np.stack(np.broadcast_arrays(np.sin(theta) * np.cos(phi), np.cos(theta), -np.sin(theta) * np.sin(phi)),
                    axis=-1).reshape(-1, 3)
    grid = np.arange((stacks + 1) * (slices + 1)).reshape(stacks + 1, slices + 1)
    a, b, c, d = grid[:-1, :-1], grid[1:, :-1], grid[1:, 1:], grid[:-1, 1:]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return np.asarray(centre) + grow * radius * unit, faces.astype(np.uint32)


def _triangle_arrays(obj) -> tuple[np.ndarray, np.ndarray]:
    """Unindexed world-space (3F, 3) positions and unit normals of a triangle object, as the tracer has them."""
    from phonglab.geometry.objects import face_normals, normalised, triangles

    vertices, faces, normals, smooth = triangles(obj)
    matrix, normal_matrix = obj.transform.matrix, obj.transform.normal_matrix
    world = vertices @ matrix[:3, :3].T + matrix[:3, 3]
    if smooth:
        shading = normalised(normals @ normal_matrix.T)[faces]
    else:
        shading = np.repeat(normalised(face_normals(vertices, faces) @ normal_matrix.T)[:, None], 3, axis=1)
    return world[faces].reshape(-1, 3), shading.reshape(-1, 3)


class RasterPeer:
    """One scene prepared for llvmpipe: programs compiled, geometry in vertex buffers.

    Parameters
    ----------
    scene
        A `phonglab.scene.load.Scene` with a perspective camera, the slide model and spheres, meshes, boxes
        and rectangular planes; its ``render`` width, height and samples set the picture.

    Raises
    ------
    MesaUnavailable
        Where OSMesa cannot give a float context.
    """

    def __init__(self, scene) -> None:
        from OpenGL.GL import shaders

        from phonglab.geometry.camera import PerspectiveCamera
        from phonglab.geometry.objects import Sphere, is_triangle_object

        settings = scene.render
        if not isinstance(scene.camera, PerspectiveCamera):
            raise ValueError("the raster peer draws perspective cameras only")
        self.width, self.height, self.samples = settings.width, settings.height, settings.samples
        self._context = OSMesaContext(self.width, self.height)
        self._context.require_float32()
        GL = self.GL = self._context.GL
        self.renderer, self.version = self._context.info.renderer, self._context.info.version
        for target in (GL.GL_CLAMP_VERTEX_COLOR, GL.GL_CLAMP_FRAGMENT_COLOR, GL.GL_CLAMP_READ_COLOR):
            GL.glClampColor(target, GL.GL_FALSE)
        for cap in (GL.GL_BLEND, GL.GL_DITHER, GL.GL_SCISSOR_TEST):
            GL.glDisable(cap)
        self._shaded, self._ambient = shaded_lights(scene.lights, settings.model)
        lights = {"lights": len(self._shaded)}

        def program(vertex: str, fragment: str):
            return shaders.compileProgram(shaders.compileShader(vertex, GL.GL_VERTEX_SHADER),
                                          shaders.compileShader(fragment % lights if "%(" in fragment else fragment,
                                                                GL.GL_FRAGMENT_SHADER), validate=False)

        self._triangles = program(_TRIANGLES_VERTEX, _TRIANGLES_FRAGMENT)
        self._spheres = program(_SPHERE_VERTEX, _SPHERE_FRAGMENT)
        self._resolve = program(_RESOLVE_VERTEX, _RESOLVE_FRAGMENT)
        self._framebuffer()
        camera = scene.camera
        self._eye = np.asarray(camera.position, np.float64)
        view = np.linalg.inv(camera.world_from_camera)
        # y flipped, so that framebuffer row 0 (GL's bottom row) holds the picture's top row, as render()'s
        # row 0 is: the picture is read back as it is, no copy to turn it over
        flip = np.diag([1.0, -1.0, 1.0, 1.0])
        self._view_projection = flip @ _perspective(camera, self.width / self.height, 0.05, 500.0) @ view
        self._materials = [material for _, material in scene.materials]
        self._draws = []  # (program, material index, vertex count, buffers, per-object uniforms)
        for index, obj in enumerate(scene.objects):
            if isinstance(obj, Sphere):
                self._draws.append(self._sphere_draw(obj))
            elif is_triangle_object(obj):
                self._draws.append(self._triangle_draw(obj))
            else:
                raise ValueError(f"objects[{index}]: the raster peer cannot draw {type(obj).__name__} "
                                 "(an infinite plane)")
        self._triangle = np.array([[-1.0, -1.0], [3.0, -1.0], [-1.0, 3.0]], dtype=np.float32)
        self._context.check("preparing the scene")

    # -- set-up -----------------------------------------------------------------------------------------------
    def _framebuffer(self) -> None:
        """The n·W × n·H RGBA32F colour texture and float depth buffer the objects are drawn into."""
        GL = self.GL
        big = (self.width * self.samples, self.height * self.samples)
        self._colour = GL.glGenTextures(1)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self._colour)
        GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGBA32F, *big, 0, GL.GL_RGBA, GL.GL_FLOAT, None)
        for parameter in (GL.GL_TEXTURE_MIN_FILTER, GL.GL_TEXTURE_MAG_FILTER):
            GL.glTexParameteri(GL.GL_TEXTURE_2D, parameter, GL.GL_NEAREST)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAX_LEVEL, 0)
        depth = GL.glGenRenderbuffers(1)
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, depth)
        GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_DEPTH_COMPONENT32F, *big)
        self._fbo = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self._fbo)
        GL.glFramebufferTexture2D(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_TEXTURE_2D, self._colour, 0)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_RENDERBUFFER, depth)
        status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
        if status != GL.GL_FRAMEBUFFER_COMPLETE:
            raise MesaUnavailable(f"the {big[0]}x{big[1]} float framebuffer object is incomplete (0x{status:04x})")
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)

    def _buffer(self, array: np.ndarray, target=None):
        GL = self.GL
        target = GL.GL_ARRAY_BUFFER if target is None else target
        name = GL.glGenBuffers(1)
        GL.glBindBuffer(target, name)
        GL.glBufferData(target, array.nbytes, array, GL.GL_STATIC_DRAW)
        return name

    def _triangle_draw(self, obj) -> tuple:
        positions, normals = _triangle_arrays(obj)
        buffers = {"position": self._buffer(positions.astype(np.float32)),
                   "normal": self._buffer(normals.astype(np.float32))}
        return self._triangles, obj.material_id, len(positions), buffers, None, {}

    def _sphere_draw(self, obj) -> tuple:
        GL = self.GL
        vertices, faces = _sphere_proxy(obj.center, obj.radius)
        matrix = obj.transform.matrix
        uniforms = {"world_from_object": matrix, "normal_matrix": obj.transform.normal_matrix,
                    "eye_object": (obj.transform.object_from_world @ np.append(self._eye, 1.0))[:3],
                    "centre": np.asarray(obj.center), "radius": obj.radius}
        buffers = {"position": self._buffer(vertices.astype(np.float32))}
        elements = self._buffer(faces.ravel(), GL.GL_ELEMENT_ARRAY_BUFFER)
        # the projection's y flip mirrors the picture: outward faces wind clockwise on screen, unless the
        # object's own transform mirrors it back
        clockwise = np.linalg.det(matrix[:3, :3]) > 0
        return self._spheres, obj.material_id, faces.size, buffers, (elements, clockwise), uniforms

    def close(self) -> None:
        self._context.close()

    # -- drawing ----------------------------------------------------------------------------------------------
    def _set(self, program, name: str, value) -> None:
        GL = self.GL
        location = GL.glGetUniformLocation(program, name)
        array = np.asarray(value, np.float32)
        if array.shape == (4, 4):
            GL.glUniformMatrix4fv(location, 1, GL.GL_TRUE, array)
        elif array.shape == (3, 3):
            GL.glUniformMatrix3fv(location, 1, GL.GL_TRUE, array)
        elif array.shape == (3,):
            GL.glUniform3f(location, *(float(v) for v in array))
        else:
            GL.glUniform1f(location, float(array))

    def _draw_objects(self) -> None:
        GL = self.GL
        for program, material, count, buffers, elements, uniforms in self._draws:
            GL.glUseProgram(program)
            set_uniforms(GL, program, self._shaded, self._ambient, self._materials[material], self._eye)
            self._set(program, "view_projection", self._view_projection)
            for name, value in uniforms.items():
                self._set(program, name, value)
            locations = []
            for name, buffer in buffers.items():
                location = GL.glGetAttribLocation(program, name)
                GL.glBindBuffer(GL.GL_ARRAY_BUFFER, buffer)
                GL.glEnableVertexAttribArray(location)
                GL.glVertexAttribPointer(location, 3, GL.GL_FLOAT, GL.GL_FALSE, 0, None)
                locations.append(location)
            if elements is None:
                GL.glDisable(GL.GL_CULL_FACE)
                GL.glDrawArrays(GL.GL_TRIANGLES, 0, count)
            else:  # a sphere's proxy: its back faces would give the same hits again
                index_buffer, clockwise = elements
                GL.glEnable(GL.GL_CULL_FACE)
                GL.glFrontFace(GL.GL_CW if clockwise else GL.GL_CCW)
                GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, index_buffer)
                GL.glDrawElements(GL.GL_TRIANGLES, count, GL.GL_UNSIGNED_INT, None)
            for location in locations:
                GL.glDisableVertexAttribArray(location)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, 0)

    def draw(self) -> None:
        """Draw every sample, resolve to the picture and wait for llvmpipe (``glFinish``)."""
        GL = self.GL
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self._fbo)
        GL.glViewport(0, 0, self.width * self.samples, self.height * self.samples)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glClearColor(0.0, 0.0, 0.0, 0.0)
        GL.glClearDepth(1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        self._draw_objects()
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        GL.glViewport(0, 0, self.width, self.height)
        GL.glDisable(GL.GL_DEPTH_TEST)
        GL.glDisable(GL.GL_CULL_FACE)
        GL.glUseProgram(self._resolve)
        GL.glActiveTexture(GL.GL_TEXTURE0)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self._colour)
        GL.glUniform1i(GL.glGetUniformLocation(self._resolve, "samples"), 0)
        GL.glUniform1i(GL.glGetUniformLocation(self._resolve, "n"), self.samples)
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glVertexPointer(2, GL.GL_FLOAT, 0, self._triangle)
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, 3)
        GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
        GL.glFinish()
        self._context.check("drawing")

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """(H, W, 3) premultiplied RGB and (H, W) coverage, float32, row 0 at the top (as `render`'s)."""
        GL = self.GL
        rgb = np.empty((self.height, self.width, 3), np.float32)
        alpha = np.empty((self.height, self.width), np.float32)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        GL.glReadPixels(0, 0, self.width, self.height, GL.GL_RGB, GL.GL_FLOAT, rgb)
        GL.glReadPixels(0, 0, self.width, self.height, GL.GL_ALPHA, GL.GL_FLOAT, alpha)
        self._context.check("reading the picture")
        return rgb, alpha

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        """One steady frame: `draw`, then `read`."""
        self.draw()
        return self.read()


def agreement(peer_rgb: np.ndarray, rgb: np.ndarray) -> dict:
    """How far the peer's picture is from phonglab's: percentiles of |difference| over all channels."""
    delta = np.abs(np.asarray(peer_rgb, np.float64) - np.asarray(rgb, np.float64)).ravel()
    return {"p99_9_abs": float(np.percentile(delta, 99.9)), "p99_abs": float(np.percentile(delta, 99.0)),
            "median_abs": float(np.median(delta)), "max_abs": float(delta.max()),
            "fraction_above_1e-4": float(np.mean(delta > 1e-4)), "peak": float(np.abs(rgb).max())}


def write_files(scene, rgb: np.ndarray, alpha: np.ndarray, outdir: Path) -> tuple[Path, Path]:
    """Write the peer's EXR and PNG into ``outdir``, named after ``output.name``.

    The EXR holds R, G, B, A as float32 with the scene's compression; the PNG is 8-bit sRGB, the GL look (over
    the background, exposure, clip, encode). phonglab's file writers, which import no numba.
    """
    import OpenEXR

    from phonglab.display.encodings import srgb_encode
    from phonglab.io.exr import write_exr
    from phonglab.io.png import write_png

    OpenEXR.set_global_thread_count(len(os.sched_getaffinity(0)))  # blocks compressed in parallel, as phonglab does
    output = scene.output
    outdir.mkdir(parents=True, exist_ok=True)
    exr = write_exr(outdir / f"{output.name}.exr", rgb, compression=output.exr_compression,
                    layers={"A": (alpha, None)})
    shown = (rgb + (1.0 - alpha[..., None]) * np.asarray(scene.render.background, np.float32)) * 2.0 ** output.exposure
    png = write_png(outdir / f"{output.name}.png",
                    np.round(srgb_encode(np.clip(shown, 0.0, 1.0)) * 255.0).astype(np.uint8))
    return exr, png


def main(argv: list[str] | None = None) -> int:
    """The peer process: scene file → EXR + PNG, like ``phonglab render``."""
    parser = argparse.ArgumentParser(description="the default scene (or SCENE) drawn by llvmpipe")
    parser.add_argument("scene", nargs="?", type=Path)
    parser.add_argument("--width", type=int)
    parser.add_argument("--height", type=int)
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    from phonglab.scene.load import DEFAULT_SCENE, load_scene

    overrides = {("render", key): value for key, value in (("width", args.width), ("height", args.height))
                 if value is not None}
    scene = load_scene(args.scene or DEFAULT_SCENE, overrides)
    peer = RasterPeer(scene)
    rgb, alpha = peer.frame()
    peer.close()
    paths = write_files(scene, rgb, alpha, args.output)
    print(f"raster peer: wrote {paths[0]} and {paths[1]} ({time.perf_counter() - start:.2f} s after start-up)",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
