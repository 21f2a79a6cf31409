"""Benchmark shade(): a 1920×1080 float32 G-buffer with 8 point and spot lights.

Prints the median time of several runs and pixel·lights per second.

    python scripts/bench_shade.py [--width 1920 --height 1080 --lights 8 --repeats 7 --dtype float32]
"""

from __future__ import annotations

import numpy as np

from _bench_setup import MATERIAL, frame_parser, make_gbuffer, make_lights, median_time
from phonglab import LightModel, shade


def main() -> None:
    parser = frame_parser(__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--dtype", choices=("float32", "float64"), default="float32")
    parser.add_argument("--model", choices=("slides", "opengl"), default="slides")
    args = parser.parse_args()
    points, normals = make_gbuffer(args.width, args.height, np.dtype(args.dtype))
    lights = make_lights(args.lights)
    material = MATERIAL
    model = getattr(LightModel, args.model)()
    shade(points, normals, lights, material, model)  # compile / warm up
    median = median_time(lambda: shade(points, normals, lights, material, model), args.repeats)
    rate = args.width * args.height * args.lights / median
    print(f"shade {args.width}x{args.height} {args.dtype} {args.lights} lights ({args.model}): "
          f"median {median * 1e3:.1f} ms of {args.repeats} runs, {rate / 1e6:.1f} M pixel·lights/s")


if __name__ == "__main__":
    main()
