"""Time a whole render: 1920×1080, a 100k-triangle mesh plus spheres and a floor, 8 point and spot lights.

Usage: ``python scripts/bench_render.py [--runs N] [--samples n] [--width W --height H]``. Prints the median
wall time of ``render()`` (rays, BVH, G-buffer, shading, supersampling; no file writing) after a warm-up run
that compiles the kernels, and the time spent in each stage of one run.
"""

from __future__ import annotations

import cProfile
import pstats
import statistics
import time

import trimesh

from _bench_setup import frame_parser
from phonglab.render import render
from phonglab.scene.load import scene_from_dict


def bench_scene(width: int, height: int, samples: int, mesh_path: str) -> dict:
    """The scene as a dict: torus mesh (100 000 triangles), three spheres, a floor, 4 point + 4 spot lights."""
    lights = []
    for i in range(8):
        x = -3.0 + 6.0 * i / 7
        common = {"position": [x, 3.0, 2.0 - (i % 3)], "diffuse": [0.5, 0.45, 0.4], "specular": [0.6, 0.6, 0.6],
                  "attenuation": [1.0, 0.05, 0.02]}
        if i % 2:
            lights.append({"type": "spot", "direction": [-x * 0.2, -1.0, -0.3], "cutoff": 35.0, "exponent": 8.0,
                           **common})
        else:
            lights.append({"type": "point", **common})
    return {
        "render": {"width": width, "height": height, "samples": samples},
        "camera": {"position": [0.0, 1.5, 6.0], "look_at": [0.0, 0.0, 0.0], "fov": 45.0},
        "materials": {"gold": {"preset": "gold"}, "chrome": {"preset": "chrome"},
                      "plastic": {"preset": "red plastic"}, "floor": {"diffuse": [0.5, 0.5, 0.5]}},
        "lights": lights,
        "objects": [
            {"type": "mesh", "path": mesh_path, "material": "gold", "rotate": [60.0, 0.0, 0.0]},
            {"type": "sphere", "center": [-2.2, 0.0, 0.0], "radius": 0.7, "material": "chrome"},
            {"type": "sphere", "center": [2.2, 0.0, 0.0], "radius": 0.7, "material": "plastic"},
            {"type": "sphere", "center": [0.0, 1.6, -1.5], "radius": 0.5, "material": "chrome"},
            {"type": "plane", "point": [0.0, -1.0, 0.0], "normal": [0.0, 1.0, 0.0], "material": "floor"},
        ],
    }


def main() -> None:
    parser = frame_parser(__doc__.splitlines()[0], lights=False)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--samples", type=int, default=1)
    parser.add_argument("--profile", action="store_true", help="print the ten most expensive calls of one run")
    args = parser.parse_args()
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        mesh_path = str(Path(folder) / "torus.ply")
        trimesh.creation.torus(1.0, 0.35, major_sections=250, minor_sections=200).export(mesh_path)
        scene = scene_from_dict(bench_scene(args.width, args.height, args.samples, mesh_path))
    triangles = sum(len(o.faces) for o in scene.objects if hasattr(o, "faces"))
    render(scene)  # warm-up: compiles or loads the kernels
    times = []
    for _ in range(args.runs):
        start = time.perf_counter()
        render(scene)
        times.append(time.perf_counter() - start)
    print(f"render {args.width}x{args.height}, {args.samples ** 2} samples/pixel, {triangles} triangles + 3 "
          f"spheres + plane, 8 lights: median {statistics.median(times):.3f} s of {args.runs} "
          f"(min {min(times):.3f} s)")
    if args.profile:
        profile = cProfile.Profile()
        profile.runcall(render, scene)
        pstats.Stats(profile).sort_stats("cumulative").print_stats(12)


if __name__ == "__main__":
    main()
