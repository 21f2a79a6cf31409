"""PNG encoding: phonglab's filtered encoder against pypng's unfiltered one and OpenImageIO's (libpng).

Reads a render's EXR (default: renders the default scene at 1920×1080 into a temporary folder), takes it through
the default display path to 16-bit (and 8-bit) code values, writes each PNG a few times and reports the median
time and the file size; the files read back equal to the code values. Run from the repository root::

    python scripts/bench_png.py [RENDER.exr] [--repeat 5]
"""

from __future__ import annotations

import argparse
import io
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import png as pypng

from phonglab.display import quantize, to_display
from phonglab.io.exr import read_exr
from phonglab.io.png import read_png, write_png


def _pypng_unfiltered(path: Path, codes: np.ndarray) -> None:
    height, width, _ = codes.shape
    writer = pypng.Writer(width, height, greyscale=False, bitdepth=8 * codes.dtype.itemsize)
    buffer = io.BytesIO()
    writer.write(buffer, codes.reshape(height, width * 3))
    path.write_bytes(buffer.getvalue())


def _oiio(path: Path, codes: np.ndarray) -> None:
    kind = oiio.UINT16 if codes.dtype == np.uint16 else oiio.UINT8
    output = oiio.ImageOutput.create(str(path))
    output.open(str(path), oiio.ImageSpec(codes.shape[1], codes.shape[0], 3, kind))
    output.write_image(codes)
    output.close()


def _timed(function, path: Path, codes: np.ndarray, repeat: int) -> tuple[float, int]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function(path, codes)
        times.append(time.perf_counter() - start)
    return statistics.median(times), path.stat().st_size


def _render(folder: Path) -> Path:
    subprocess.run([sys.executable, "-m", "phonglab", "render", "-o", str(folder), "--width", "1920",
                    "--height", "1080", "-q"], check=True)
    return folder / "default.exr"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("exr", nargs="?", type=Path)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        rgb = read_exr(args.exr or _render(folder))[0]
        print(f"{rgb.shape[1]}×{rgb.shape[0]}, median of {args.repeat}")
        print(f"{'bits':>4} {'writer':<22} {'time (ms)':>10} {'size (KiB)':>11} {'size / OIIO':>12}")
        for bits in (16, 8):
            codes = quantize(to_display(rgb, "clip"), bits)
            rows = {}
            for name, function in (("phonglab (filtered)", lambda p, c: write_png(p, c)),
                                   ("pypng (unfiltered)", _pypng_unfiltered), ("OpenImageIO (libpng)", _oiio)):
                path = folder / f"{bits}-{name.split()[0]}.png"
                rows[name] = _timed(function, path, codes, args.repeat)
                assert np.array_equal(read_png(path)[0], codes), name
            reference = rows["OpenImageIO (libpng)"][1]
            for name, (seconds, size) in rows.items():
                print(f"{bits:>4} {name:<22} {seconds * 1e3:>10.1f} {size / 1024:>11.0f} {size / reference:>12.2f}")


if __name__ == "__main__":
    main()
