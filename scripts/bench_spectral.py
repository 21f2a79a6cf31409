"""Benchmark spectral mode: shade() with RGB weights vs spectral weights, and factorised vs brute force.

A 1920×1080 float32 G-buffer with 8 point and spot lights (bench_shade.py's scene). The spectral frame
includes building the weights once, as a render would (named spectra: no upsampling solve; the cold and warm
cost of Jakob 2019 upsampling for the same scene given as RGB is printed separately). The brute force
evaluates shade() once per wavelength and integrates afterwards, on a smaller buffer, and is scaled per pixel.

    python scripts/bench_spectral.py [--width 1920 --height 1080 --lights 8 --repeats 7 --brute-pixels 65536]
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import phonglab.spectra.upsampling as upsampling
import phonglab.spectra.weights as spectral_terms
from _bench_setup import MATERIAL, frame_parser, make_gbuffer, make_lights, median_time
from phonglab import LightModel, Material, shade
from phonglab.shading.weights import ShadingWeights
from phonglab.spectra import (
    Colorimetry,
    SpectralGrid,
    SpectralLight,
    SpectralMaterial,
    blackbody,
    illuminant,
    reflectance,
    spectral_inputs,
)

ILLUMINANTS = ("D65", "A", "FL2", "LED-B1", "D50", "FL11", "LED-RGB1", "HP1")


def spectral_scene(lights, grid):
    """The benchmark's lights with named spectra (illuminants and blackbodies at their RGB luminance)."""
    scene = []
    for i, light in enumerate(lights):
        level = float(np.mean(light.diffuse))
        source = (illuminant(ILLUMINANTS[i % len(ILLUMINANTS)], grid, level) if i % 3
                  else blackbody(2700 + 500 * i, grid, level))
        scene.append(SpectralLight(light, diffuse=source, specular=source))
    return scene


def brute_force(points, normals, lights, material, model, colorimetry):
    """shade() per wavelength with scalar weights, then integrated (the tests' reference)."""
    inputs = spectral_inputs(lights, material, colorimetry=colorimetry)
    terms = ("ambient", "diffuse", "specular")
    r = {t: spectral_terms._term_values(getattr(material, t), colorimetry, "reflectance", t) for t in terms}
    e = spectral_terms._term_values(material.emission, colorimetry, "light", "emission")
    i = {t: np.array([spectral_terms._term_values(getattr(sl, t), colorimetry, "light", t) for sl in lights])
         for t in ("ambient", "diffuse", "specular")}
    radiance = np.zeros(points.shape[:-1] + (len(colorimetry.grid),), dtype=np.float32)
    plain = [Material(shininess=material.shininess)]
    for k in range(len(colorimetry.grid)):
        triple = lambda a: np.repeat(np.asarray(a)[..., None], 3, axis=-1)  # noqa: E731
        weights = ShadingWeights(
            ambient=triple(r["ambient"][k] * i["ambient"][None, :, k]),
            diffuse=triple(r["diffuse"][k] * i["diffuse"][None, :, k]),
            specular=triple(r["specular"][k] * i["specular"][None, :, k]),
            emission=triple([e[k]]), global_ambient=triple([0.0]), shininess=np.array([material.shininess]))
        radiance[..., k] = shade(points, normals, inputs.lights, plain, model, weights=weights)[..., 0]
    return colorimetry.RGB(radiance)


def main() -> None:
    parser = frame_parser(__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--brute-pixels", type=int, default=256 * 256)
    parser.add_argument("--wavelengths", type=int, default=81, help="brute-force grid size (81: 380–780 nm at 5 nm)")
    args = parser.parse_args()
    points, normals = make_gbuffer(args.width, args.height, np.float32)
    lights = make_lights(args.lights)
    model = LightModel.slides()
    rgb_material = MATERIAL
    grid = SpectralGrid()
    colorimetry = Colorimetry(grid)
    material = SpectralMaterial(ambient=reflectance("BabelColor Average/neutral 3.5 (1.05 D)", grid),
                                diffuse=reflectance("BabelColor Average/light skin", grid),
                                specular=reflectance("BabelColor Average/neutral 6.5 (.44 D)", grid), shininess=32)
    scene = spectral_scene(lights, grid)

    def rgb_frame():
        return shade(points, normals, lights, rgb_material, model)

    def spectral_frame():
        inputs = spectral_inputs(scene, material, colorimetry=colorimetry, model=model)
        return shade(points, normals, inputs.lights, inputs.material, model, weights=inputs.weights)

    rgb_frame(), spectral_frame()  # compile / warm up
    rgb_times, spectral_times = [], []
    for _ in range(args.repeats):  # interleaved, so both see the same machine state
        rgb_times.append(median_time(rgb_frame, 1))
        spectral_times.append(median_time(spectral_frame, 1))
    rgb, spectral = statistics.median(rgb_times), statistics.median(spectral_times)
    weights_time = median_time(lambda: spectral_inputs(scene, material, colorimetry=colorimetry, model=model),
                               args.repeats)
    print(f"{args.width}x{args.height} float32, {args.lights} lights, {len(grid)} wavelengths, "
          f"median of {args.repeats}:")
    print(f"  RGB weights      {rgb * 1e3:8.1f} ms")
    print(f"  spectral weights {spectral * 1e3:8.1f} ms  (weights built in {weights_time * 1e3:.2f} ms)")
    print(f"  spectral / RGB   {spectral / rgb:8.3f}  (target <= 1.05)")

    # Jakob 2019 upsampling of the RGB scene: cold (solves) and warm (cached)
    upsampling._UPSAMPLED.clear()
    start = time.perf_counter()
    spectral_inputs(lights, rgb_material, colorimetry=colorimetry, model=model)
    cold = time.perf_counter() - start
    warm = median_time(lambda: spectral_inputs(lights, rgb_material, colorimetry=colorimetry, model=model),
                       args.repeats)
    print(f"  RGB scene upsampled with Jakob 2019: {cold * 1e3:.0f} ms cold (one solve per distinct colour), "
          f"{warm * 1e3:.2f} ms cached")

    side = int(np.sqrt(args.brute_pixels))
    small_points, small_normals = make_gbuffer(side, side, np.float32)
    brute_grid = SpectralGrid(380, 780, 400 / (args.wavelengths - 1))
    brute_colorimetry = Colorimetry(brute_grid)
    brute_material = SpectralMaterial(**{t: reflectance(f"BabelColor Average/{n}", brute_grid) for t, n in
                                         (("ambient", "neutral 3.5 (1.05 D)"), ("diffuse", "light skin"),
                                          ("specular", "neutral 6.5 (.44 D)"))}, shininess=32)
    brute_scene = spectral_scene(lights, brute_grid)

    def factorised_small():
        inputs = spectral_inputs(brute_scene, brute_material, colorimetry=brute_colorimetry)
        return shade(small_points, small_normals, inputs.lights, inputs.material, model, weights=inputs.weights)

    factorised_small()
    fast = median_time(factorised_small, args.repeats)
    reference = brute_force(small_points, small_normals, brute_scene, brute_material, model, brute_colorimetry)
    slow = median_time(lambda: brute_force(small_points, small_normals, brute_scene, brute_material, model,
                                     brute_colorimetry), 3)
    error = np.abs(factorised_small() - reference).max() / np.abs(reference).max()
    print(f"{side}x{side} float32, {len(brute_grid)} wavelengths: factorised {fast * 1e3:.1f} ms, brute force "
          f"{slow * 1e3:.0f} ms, brute / factorised {slow / fast:.0f}x (max relative difference {error:.1e})")


if __name__ == "__main__":
    main()
