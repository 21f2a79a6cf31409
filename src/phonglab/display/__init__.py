"""Display: exposure, tone mapping, OpenColorIO, encodings and quantisation of scene-linear RGB.

- `encodings`: transfer functions and `Encoding` (whose primaries are entries of `phonglab.spaces`);
- `tonemap`: the tone curves;
- `ocio`: OpenColorIO display/view transforms (PyOpenColorIO loads on first use);
- `transforms`: the registry of displays and `to_display`;
- `quantize`: dither and quantisation to code values.

colour-science, colour-hdri and OpenColorIO load only when a display that needs them is used.
"""

from .encodings import (
    ENCODINGS,
    Encoding,
    clip,
    decode,
    encode,
    gamma22_decode,
    gamma22_encode,
    get_encoding,
    srgb_decode,
    srgb_encode,
)
from .ocio import ACES_CONFIG
from .quantize import dither, quantize
from .tonemap import (
    TONEMAPS,
    ToneMap,
    fit_peak,
    luminance,
    luminance_weights,
    tonemap,
    tonemap_agx,
    tonemap_pbr_neutral,
    tonemap_reinhard,
)
from .transforms import (
    DISPLAY_DESCRIPTIONS,
    DISPLAYS,
    HUE_PRESERVING_DISPLAYS,
    display_aces,
    display_agx,
    display_clip,
    display_linear,
    display_ocio,
    display_pbr_neutral,
    display_reinhard,
    exposure,
    list_displays,
    to_display,
)

__all__ = [
    "ACES_CONFIG",
    "DISPLAYS",
    "DISPLAY_DESCRIPTIONS",
    "ENCODINGS",
    "Encoding",
    "HUE_PRESERVING_DISPLAYS",
    "TONEMAPS",
    "ToneMap",
    "clip",
    "decode",
    "display_aces",
    "display_agx",
    "display_clip",
    "display_linear",
    "display_ocio",
    "display_pbr_neutral",
    "display_reinhard",
    "dither",
    "encode",
    "exposure",
    "fit_peak",
    "gamma22_decode",
    "gamma22_encode",
    "get_encoding",
    "list_displays",
    "luminance",
    "luminance_weights",
    "quantize",
    "srgb_decode",
    "srgb_encode",
    "to_display",
    "tonemap",
    "tonemap_agx",
    "tonemap_pbr_neutral",
    "tonemap_reinhard",
]
