"""File formats only: OpenEXR and PNG writers and readers, atomic output, TOML reading."""

from .exr import COMPRESSIONS, REC709_D65_CHROMATICITIES, read_exr, write_exr
from .png import read_png, write_png

__all__ = [
    "COMPRESSIONS",
    "REC709_D65_CHROMATICITIES",
    "read_exr",
    "write_exr",
    "read_png",
    "write_png",
]
