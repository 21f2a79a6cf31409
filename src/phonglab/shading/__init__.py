"""Shading: the per-term weights, the compiled kernel and `shade`, arrays in and arrays out.

Importing this package loads no compiled code: `shade` imports its kernel (`kernel`, numba) on its first
call, so the spectral weights and the scene can use `ShadingWeights` and `pack_lights` without numba.
"""

from .shade import shade
from .weights import AOV_NAMES, ShadingWeights, pack_lights, rgb_weights

__all__ = [
    "AOV_NAMES",
    "ShadingWeights",
    "pack_lights",
    "rgb_weights",
    "shade",
]
