"""Files written by OpenImageIO: another tool's EXR, tagged only as a test asks."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def oiio_exr(path: Path, rgb: np.ndarray, **attributes: object) -> Path:
    """Write (H, W, 3) ``rgb`` as a float EXR with OpenImageIO, with only the given header attributes.

    ``chromaticities`` is written as OpenEXR's float[8] attribute; the others as OIIO infers their type.
    """
    import OpenImageIO as oiio

    spec = oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, oiio.FLOAT)
    for name, value in attributes.items():
        if name == "chromaticities":
            spec.attribute(name, oiio.TypeDesc("float[8]"), tuple(value))  # type: ignore[arg-type]
        else:
            spec.attribute(name, value)
    output = oiio.ImageOutput.create(str(path))
    output.open(str(path), spec)
    output.write_image(np.ascontiguousarray(rgb, dtype=np.float32))
    output.close()
    return path
