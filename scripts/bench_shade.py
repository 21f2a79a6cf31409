"""Benchmark shade(): a 1920×1080 float32 G-buffer with 8 point and spot lights.

Prints the median time of several runs and pixel·lights per second.

    python scripts/bench_shade.py [--width 1920 --height 1080 --lights 8 --repeats 7 --dtype float32]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from phonglab import LightModel, Material, PointLight, SpotLight, shade


def make_gbuffer(width: int, height: int, dtype, seed: int = 1):
    """A G-buffer of a tilted, bumpy surface in front of the eye: ((H, W, 3) points, (H, W, 3) normals)."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:height, 0:width]
    u = (x + 0.5) / width * 2 - 1
    v = (y + 0.5) / height * 2 - 1
    points = np.stack([u * 4, v * 2.25, -6 - 0.5 * u + 0.1 * np.sin(7 * v)], axis=-1)
    normals = np.stack([0.3 * np.sin(5 * u), 0.3 * np.cos(3 * v), np.ones_like(u)], axis=-1)
    normals += rng.normal(scale=0.02, size=normals.shape)
    return points.astype(dtype), normals.astype(dtype)


def make_lights(count: int, seed: int = 2):
    """``count`` lights, alternating point and spot, above and in front of the surface."""
    rng = np.random.default_rng(seed)
    lights = []
    for i in range(count):
        position = tuple(rng.uniform([-4, -3, -3], [4, 3, 0]))
        colour = tuple(rng.uniform(0.2, 1.0, 3))
        attenuation = (1.0, 0.05, 0.01)
        if i % 2:
            lights.append(SpotLight(position, direction=(0, 0, -1), cutoff=40.0, exponent=8.0,
                                    attenuation=attenuation, diffuse=colour, specular=colour))
        else:
            lights.append(PointLight(position, diffuse=colour, specular=colour, attenuation=attenuation))
    return lights


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--lights", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--dtype", choices=("float32", "float64"), default="float32")
    parser.add_argument("--model", choices=("slides", "opengl"), default="slides")
    args = parser.parse_args()
    points, normals = make_gbuffer(args.width, args.height, np.dtype(args.dtype))
    lights = make_lights(args.lights)
    material = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.6, 0.5, 0.4), specular=(0.5, 0.5, 0.5), shininess=32)
    model = getattr(LightModel, args.model)()
    shade(points, normals, lights, material, model)  # compile / warm up
    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        shade(points, normals, lights, material, model)
        times.append(time.perf_counter() - start)
    median = statistics.median(times)
    rate = args.width * args.height * args.lights / median
    print(f"shade {args.width}x{args.height} {args.dtype} {args.lights} lights ({args.model}): "
          f"median {median * 1e3:.1f} ms of {args.repeats} runs, {rate / 1e6:.1f} M pixel·lights/s")


if __name__ == "__main__":
    main()
