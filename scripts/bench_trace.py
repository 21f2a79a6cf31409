"""Time primary visibility: 1920x1080 rays against a 100k-triangle mesh, spheres and a plane.

Usage: ``python scripts/bench_trace.py [--runs N]``. Prints the median wall time of
``trace`` with a prepared ``Tracer`` (BVH built once), of ``trace`` on the object list
(BVH build included) and of the frame path (``Tracer.trace_band`` over the picture's bands of
32 rows, one thread: rays generated in the kernel, compact float32 hits), after one warm-up
call of each that also compiles the kernels.
"""

from __future__ import annotations

import argparse

import numpy as np
import trimesh

from _bench_setup import median_time
from phonglab.geometry.camera import PerspectiveCamera, generate_rays
from phonglab.geometry.objects import Mesh, Plane, Sphere, Transform
from phonglab.geometry.trace import BandHits, Tracer, trace


def bench_scene() -> list:
    """A 100 000-triangle torus, three spheres and an infinite floor."""
    torus = trimesh.creation.torus(1.0, 0.35, major_sections=250, minor_sections=200)
    mesh = Mesh(torus.vertices, torus.faces, material_id=0,
                transform=Transform(rotate=(60.0, 0.0, 0.0)))
    return [
        mesh,
        Sphere((-2.2, 0.0, 0.0), 0.7, material_id=1),
        Sphere((2.2, 0.0, 0.0), 0.7, material_id=2),
        Sphere((0.0, 1.6, -1.5), 0.5, material_id=3),
        Plane((0.0, -1.0, 0.0), (0.0, 1.0, 0.0), material_id=4),
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    objects = bench_scene()
    camera = PerspectiveCamera((0.0, 1.5, 6.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 45.0)
    origins, directions = generate_rays(camera, 1920, 1080, 1)
    tracer = Tracer(objects)
    gbuffer = tracer.trace(origins, directions)  # warm-up: compiles / loads the kernels
    print(f"triangles: {tracer.triangle_count}, rays: {gbuffer.mask.size}, "
          f"hit fraction: {gbuffer.mask.mean():.3f}")
    prepared = median_time(lambda: tracer.trace(origins, directions), args.runs)
    rays_time = median_time(lambda: generate_rays(camera, 1920, 1080, 1), args.runs)
    build = median_time(lambda: trace(objects, origins, directions), args.runs)
    frame_time = median_time(frame_path(tracer, camera, 1920, 1080), args.runs)
    print(f"generate_rays 1920x1080:        {rays_time * 1e3:8.1f} ms (median of {args.runs})")
    print(f"Tracer.trace (BVH prebuilt):    {prepared * 1e3:8.1f} ms (median of {args.runs})")
    print(f"trace(objects) incl. BVH build: {build * 1e3:8.1f} ms (median of {args.runs})")
    print(f"trace_band, all bands:          {frame_time * 1e3:8.1f} ms (median of {args.runs})")


def frame_path(tracer: Tracer, camera: PerspectiveCamera, width: int, height: int, rows: int = 32):
    """A call tracing the picture's bands of ``rows`` rows in turn with `Tracer.trace_band` (warmed up)."""
    rays = rows * width
    out = BandHits(np.empty(rays, bool), np.empty(rays, np.float32), np.empty((rays, 3), np.float32),
                   np.empty((rays, 3), np.float32), np.empty(rays, np.int32), np.empty(rays, bool))

    def call() -> None:
        for top in range(0, height, rows):
            tracer.trace_band(camera, width, height, 1, top, min(rows, height - top), out)

    call()
    return call


if __name__ == "__main__":
    main()
