"""What the benchmark scripts share: G-buffer, lights, material, frame-size arguments, median timing.

Imported by ``scripts/bench_*.py`` and ``scripts/bench.py`` (each run as ``python scripts/<name>.py``, so this
folder is on ``sys.path``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

from phonglab import Material, PointLight, SpotLight

#: The material every shading benchmark shades with (RGB).
MATERIAL = Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.6, 0.5, 0.4), specular=(0.5, 0.5, 0.5), shininess=32)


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


def frame_parser(description: str, *, lights: bool = True) -> argparse.ArgumentParser:
    """An argument parser with ``--width`` and ``--height`` (1920×1080) and, with ``lights``, ``--lights`` (8)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    if lights:
        parser.add_argument("--lights", type=int, default=8)
    return parser


def median_time(function: Callable[[], object], runs: int) -> float:
    """The median wall time of ``runs`` calls of ``function``, in seconds."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)
