"""Shading: the per-term weights, the compiled kernel and `shade`, arrays in and arrays out."""

from .shade import shade, ShadingWeights, rgb_weights, pack_lights, AOV_NAMES

__all__ = [
    "shade",
    "ShadingWeights",
    "rgb_weights",
    "pack_lights",
    "AOV_NAMES",
]
