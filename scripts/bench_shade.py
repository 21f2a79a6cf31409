"""Benchmark shade() against GLSL peers on llvmpipe: a 1920×1080 float32 G-buffer facing the viewer, 8 point lights.

`measure_shade` times, side by side in one run (interleaved rounds, medians): phonglab's ``shade()`` with the
slide model; the same call with the generic kernel it had before its variants (``tests/helpers/
generic_kernel.py``); the project's generic GLSL fragment shader (``scripts/_glsl_phong.py``: lights as uniform
arrays, a loop over them, a spot test for each); and a GLSL shader generated for these lights (`SPECIALISED`:
every light's parameters compiled in as constants, no spot factor for a point light), both drawn by Mesa
llvmpipe through OSMesa. Each image is compared with phonglab's.

    python scripts/bench_shade.py [--width 1920 --height 1080 --lights 8 --kinds point --repeats 7 --json F]

``--threads`` (default 2) sets ``NUMBA_NUM_THREADS`` and ``LP_NUM_THREADS`` before numba or Mesa load.
``--compile ROUNDS`` times instead the cold compile of the kernel variants (`measure_compile`; CPU time is
the steadier number on a shared machine).
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from _bench_setup import MATERIAL, frame_parser, make_gbuffer, make_lights

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

SPECIALISED = """#version 130
uniform sampler2D points;          // GL_RGB32F: p, world units
uniform sampler2D normals;         // GL_RGB32F: n, any non-zero length

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec3 p = texelFetch(points, texel, 0).xyz;
    vec3 n = normalize(texelFetch(normals, texel, 0).xyz);
    vec3 v = normalize(%(eye)s - p);
    vec3 colour = %(base)s;
    vec3 d;
    float dist, scale, n_dot_d;
%(lights)s
    gl_FragColor = vec4(colour, 1.0);
}
"""
"""The slide model as a fragment shader for one set of lights and one material (`specialised_source`)."""

_POSITIONAL = """    d = %(position)s - p;
    dist = length(d);
    d /= dist;
    scale = 1.0 / (%(k_c)s + (%(k_l)s + %(k_q)s * dist) * dist);
"""
_SPOT = """    n_dot_d = -dot(d, %(axis)s);
    scale *= n_dot_d >= %(cos_cutoff)s ? pow(max(n_dot_d, 0.0), %(exponent)s) : 0.0;
"""
_DIRECTIONAL = """    d = %(towards)s;
    scale = 1.0;
"""
_TERMS = """    n_dot_d = dot(n, d);
    colour += scale * (%(ambient)s + (n_dot_d > 0.0 ? %(diffuse)s * n_dot_d
                       + %(specular)s * pow(max(dot(2.0 * n_dot_d * n - d, v), 0.0), %(shininess)s) : vec3(0.0)));
"""


def _glsl(value) -> str:
    """A float or a 3-vector as a GLSL constant."""
    values = np.atleast_1d(np.asarray(value, dtype=np.float64))
    text = [repr(float(np.float32(x))) for x in values]
    return text[0] if values.size == 1 else f"vec3({', '.join(text)})"


def specialised_source(lights, material, model, eye) -> str:
    """`SPECIALISED` for these lights, ``material`` and viewer, every value a constant (the slide model only)."""
    from phonglab import AmbientLight, DirectionalLight, SpotLight

    if model.specular != "phong" or not model.local_viewer or model.two_sided or model.clamp != "none":
        raise ValueError(f"the specialised shader implements the slide model only, got {model!r}")
    shaded = [light for light in lights if not isinstance(light, AmbientLight)]
    ambient = np.asarray(model.global_ambient) + sum(np.asarray(light.colour) for light in lights
                                                     if isinstance(light, AmbientLight))
    r_a, r_d, r_s = (np.asarray(getattr(material, name)) for name in ("ambient", "diffuse", "specular"))
    blocks = []
    for light in shaded:
        if isinstance(light, DirectionalLight):
            towards = -np.asarray(light.direction) / np.linalg.norm(light.direction)
            block = _DIRECTIONAL % {"towards": _glsl(towards)}
        else:
            k_c, k_l, k_q = light.attenuation
            block = _POSITIONAL % {"position": _glsl(light.position), "k_c": _glsl(k_c), "k_l": _glsl(k_l),
                                   "k_q": _glsl(k_q)}
            if isinstance(light, SpotLight) and light.cutoff != 180.0:
                block += _SPOT % {"axis": _glsl(light.direction), "cos_cutoff": _glsl(light.cos_cutoff),
                                  "exponent": _glsl(light.exponent)}
        block += _TERMS % {"ambient": _glsl(r_a * np.asarray(light.ambient)),
                           "diffuse": _glsl(r_d * np.asarray(light.diffuse)),
                           "specular": _glsl(r_s * np.asarray(light.specular)),
                           "shininess": _glsl(material.shininess)}
        blocks.append(block)
    base = np.asarray(material.emission) + r_a * np.asarray(ambient)
    return SPECIALISED % {"eye": _glsl(eye), "base": _glsl(base), "lights": "".join(blocks)}


def specialised_peer(width: int, height: int):
    """A `GlslPhong` whose ``set_lighting`` compiles `specialised_source` (no uniforms but the G-buffer)."""
    from OpenGL.GL import shaders

    from _glsl_phong import VERTEX_SHADER, GlslPhong

    class SpecialisedPhong(GlslPhong):
        def set_lighting(self, lights, material, model, eye=(0.0, 0.0, 0.0)) -> None:
            GL = self.GL
            program = shaders.compileProgram(
                shaders.compileShader(VERTEX_SHADER, GL.GL_VERTEX_SHADER),
                shaders.compileShader(specialised_source(lights, material, model, eye), GL.GL_FRAGMENT_SHADER),
                validate=False)
            if self._program is not None:
                GL.glDeleteProgram(self._program)
            self._program, self._lights = program, -1
            GL.glUseProgram(program)
            GL.glUniform1i(GL.glGetUniformLocation(program, "points"), 0)
            GL.glUniform1i(GL.glGetUniformLocation(program, "normals"), 1)
            self._check("compiling the specialised shader")

    return SpecialisedPhong(width, height)


def bench_lights(count: int, kinds: str):
    """``count`` lights: `make_lights`' point and spot lights (``kinds`` "mixed"), or all of them as points."""
    from phonglab import PointLight

    lights = make_lights(count)
    if kinds == "point":
        lights = [PointLight(light.position, diffuse=light.diffuse, specular=light.specular,
                             attenuation=light.attenuation) for light in lights]
    return lights


def _relative_difference(image: np.ndarray, reference: np.ndarray) -> float:
    """The largest |image − reference| relative to the reference's largest channel value."""
    return float(np.abs(image.astype(np.float64) - reference).max() / np.abs(reference).max())


def _generic_shade(shade: Callable, *arguments, **keywords):
    """``shade(...)`` with the kernel phonglab had before its variants (`helpers.generic_kernel`)."""
    from helpers import generic_kernel
    from phonglab.shading import kernel

    variants = kernel.shade_kernel
    kernel.shade_kernel = generic_kernel.shade_kernel
    try:
        return shade(*arguments, **keywords)
    finally:
        kernel.shade_kernel = variants


def measure_shade(repeat: int = 7, width: int = 1920, height: int = 1080, lights: int = 8,
                  kinds: str = "point") -> dict:
    """Time phonglab's ``shade()`` and its GLSL peers side by side; return medians, ratios and differences.

    Parameters
    ----------
    repeat
        Interleaved rounds (one call of each implementation per round) after one warm-up call each (≥ 5 for
        a median worth reporting).
    width, height
        The G-buffer's size (samples); float32, from `make_gbuffer`.
    lights
        Number of lights, ``kinds`` "point" (all point lights) or "mixed" (point and spot alternately).

    Returns
    -------
    dict
        ``implementations``: for ``phonglab``, ``phonglab_generic_kernel``, ``glsl_generic`` and
        ``glsl_specialised``, ``median_s``, ``times_s`` and the largest difference of its image from
        phonglab's (relative to its largest value); ``ratios``: phonglab's median over each other's;
        ``llvmpipe``: the renderer string (absent with a note where Mesa is unavailable).
    """
    from phonglab import LightModel, shade

    points, normals = make_gbuffer(width, height, np.float32)
    scene = bench_lights(lights, kinds)
    model, eye = LightModel.slides(), (0.0, 0.0, 0.0)
    calls: dict[str, Callable[[], np.ndarray | None]] = {
        "phonglab": lambda: shade(points, normals, scene, MATERIAL, model, eye=eye),
        "phonglab_generic_kernel": lambda: _generic_shade(shade, points, normals, scene, MATERIAL, model, eye=eye),
    }
    result: dict = {"width": width, "height": height, "lights": lights, "kinds": kinds, "repeat": repeat,
                    "threads": os.environ.get("NUMBA_NUM_THREADS"), "notes": [], "implementations": {}}
    peers = []
    try:
        from _glsl_phong import GlslPhong, MesaUnavailable

        for name, make in (("glsl_generic", GlslPhong), ("glsl_specialised", specialised_peer)):
            peer = make(width, height)
            peer.set_gbuffer(points, normals)
            peer.set_lighting(scene, MATERIAL, model, eye)
            peers.append((name, peer))
            result["llvmpipe"] = {"renderer": peer.renderer, "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS")}
    except (ImportError, MesaUnavailable) as error:  # type: ignore[misc]
        result["notes"].append(f"llvmpipe skipped: {error}")
    images = {name: call() for name, call in calls.items()}  # warms up (compiles) each path
    for name, peer in peers:
        peer.draw()  # the shader's JIT and the first-touch page faults
        images[name] = peer.read()
        calls[name] = peer.draw
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(repeat):
        for name, call in calls.items():
            start = time.perf_counter()
            call()
            times[name].append(time.perf_counter() - start)
    for _, peer in peers:
        peer.close()
    reference = images["phonglab"]
    for name, samples in times.items():
        result["implementations"][name] = {"median_s": statistics.median(samples), "times_s": samples,
                                           "difference_to_phonglab": _relative_difference(images[name], reference)}
    phonglab = result["implementations"]["phonglab"]["median_s"]
    result["ratios"] = {f"phonglab_to_{name}": phonglab / entry["median_s"]
                        for name, entry in result["implementations"].items() if name != "phonglab"}
    return result


COMPILE_VARIANTS = (("phong", ("spot", "directional", "point"), "float32"), ("phong", ("point",), "float32"),
                    ("blinn", ("spot", "directional", "point"), "float32"),
                    ("phong", ("spot", "directional", "point"), "float64"))
"""The kernel variants `measure_compile` times: (specular model, light kinds, dtype); the first is the default
scene's."""

_COMPILE_CHILD = """
import sys, time
import numpy as np
import numba
from phonglab import DirectionalLight, LightModel, Material, PointLight, SpotLight, shade
numba.njit(lambda a: a[0])(np.ones(1))  # numba's own start-up, which the first kernel of a process pays
specular, kinds, dtype = sys.argv[1], sys.argv[2].split(","), np.dtype(sys.argv[3])
make = {"point": lambda: PointLight((0, 1, 2)), "directional": lambda: DirectionalLight((0, -1, -1)),
        "spot": lambda: SpotLight((0, 1, 2), (0, 0, -1), cutoff=30.0)}
points = np.zeros((300, 3), dtype)
normals = np.tile(np.array([0, 0, 1], dtype), (300, 1))
wall, cpu = time.perf_counter(), time.process_time()
shade(points, normals, [make[k]() for k in kinds], Material(), LightModel.slides(specular=specular))
print(time.perf_counter() - wall, time.process_time() - cpu)
"""


def measure_compile(rounds: int = 1) -> list[dict]:
    """Cold compile time of each of `COMPILE_VARIANTS`: its first ``shade()`` call in a fresh process.

    Each run gets an empty ``NUMBA_CACHE_DIR`` (so nothing is loaded from numba's cache) and pays numba's own
    start-up before it is timed. Returns, per variant, the smallest wall and CPU time of ``rounds`` runs (s).
    """
    import subprocess
    import tempfile

    results = []
    for specular, kinds, dtype in COMPILE_VARIANTS:
        runs = []
        for _ in range(rounds):
            with tempfile.TemporaryDirectory(prefix="phonglab-numba-cache-") as cache:
                done = subprocess.run([sys.executable, "-c", _COMPILE_CHILD, specular, ",".join(kinds), dtype],
                                      env={**os.environ, "NUMBA_CACHE_DIR": cache}, capture_output=True,
                                      text=True, check=True)
            runs.append([float(v) for v in done.stdout.split()])
        results.append({"specular": specular, "kinds": kinds, "dtype": dtype,
                        "wall_s": min(w for w, _ in runs), "cpu_s": min(c for _, c in runs)})
    return results


def main() -> None:
    parser = frame_parser(__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--kinds", choices=("point", "mixed"), default="point")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--json", type=Path, help="also write the result here")
    parser.add_argument("--compile", type=int, metavar="ROUNDS", default=0,
                        help="instead: the cold compile time of the kernel variants, best of ROUNDS fresh processes")
    args = parser.parse_args()
    os.environ.setdefault("NUMBA_NUM_THREADS", str(args.threads))  # before numba and Mesa load
    os.environ.setdefault("LP_NUM_THREADS", str(args.threads))
    if args.compile:
        print(f"kernel variants, first shade() call with an empty numba cache, best of {args.compile}:")
        for entry in measure_compile(args.compile):
            print(f"  {entry['specular']:5s} {'+'.join(entry['kinds']):24s} {entry['dtype']:7s} "
                  f"{entry['wall_s']:5.2f} s wall, {entry['cpu_s']:5.2f} s CPU")
        return
    result = measure_shade(args.repeats, args.width, args.height, args.lights, args.kinds)
    pixel_lights = args.width * args.height * args.lights
    print(f"shade {args.width}x{args.height} float32, {args.lights} {args.kinds} lights (slides), "
          f"median of {args.repeats} interleaved rounds:")
    for name, entry in result["implementations"].items():
        print(f"  {name:24s} {entry['median_s'] * 1e3:8.1f} ms  {pixel_lights / entry['median_s'] / 1e6:7.1f} M "
              f"pixel·lights/s  max |diff| to phonglab {entry['difference_to_phonglab']:.2e}")
    for name, ratio in result["ratios"].items():
        print(f"  {name}: {ratio:.2f}x")
    for note in result["notes"]:
        print(f"  note: {note}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
