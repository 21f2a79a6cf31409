"""Write a render's files: ``<name>.exr`` (scene-linear, unclamped) and ``<name>.png`` (display-encoded).

Both files carry the same provenance (phonglab version, scene SHA-256, model preset and flags). Each is
written to a temporary file in the output folder and renamed into place, so an existing file is replaced
whole or not at all.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import __version__
from .display import quantize, to_display
from .io.exr import write_exr
from .io.png import write_png
from .render import AOV_LAYERS, RenderResult
from .scene.load import OutputSettings, Scene
from .spaces import WorkingSpace, working_space

__all__ = ["provenance", "write_outputs", "output_paths"]


def provenance(scene: Scene) -> dict[str, str]:
    """String attributes describing how a picture was made."""
    settings = scene.render
    return {
        "phonglab_version": __version__,
        "scene": scene.source.name if scene.source is not None else "<dict>",
        "scene_sha256": scene.sha256,
        "model": settings.model_name,
        "model_flags": json.dumps(settings.model.flags, sort_keys=True),
        "samples_per_pixel": str(settings.samples**2),
        "working_space": settings.colour_space,
        "mode": settings.mode,
    }


def output_paths(scene: Scene, outdir: Path) -> tuple[Path, Path]:
    """The EXR and PNG paths a render of ``scene`` writes in ``outdir``."""
    return outdir / f"{scene.output.name}.exr", outdir / f"{scene.output.name}.png"


def write_outputs(scene: Scene, result: RenderResult, outdir: str | Path) -> tuple[Path, Path]:
    """Write ``result`` as EXR (with the AOV layers it has) and PNG (through the scene's display transform;
    by default the GL look: exposure, clamp, sRGB).

    The EXR is in the working space (its ``chromaticities`` and ``colourSpace`` say which); the display
    transform converts to the display's primaries (Bradford adaptation where the whites differ).

    Returns the two paths. ``outdir`` is created if needed.
    """
    outdir = Path(outdir)
    exr_path, png_path = output_paths(scene, outdir)
    attributes = provenance(scene)
    settings = scene.output
    space = working_space(scene.render.colour_space)
    code_values = display_code_values(result.rgb, settings, space)  # may reject an OCIO view: nothing written yet
    outdir.mkdir(parents=True, exist_ok=True)
    layers = {name: (np.asarray(array), AOV_LAYERS[name]) for name, array in result.aovs.items()}
    write_exr(exr_path, result.rgb, half=settings.exr_half, compression=settings.exr_compression,
              chromaticities=space.chromaticities, colour_space=space.exr_name, attributes=attributes,
              layers=layers or None)
    png_text = dict(attributes, exposure_ev=f"{settings.exposure:g}", display=settings.display,
                    encoding=settings.encoding)
    write_png(png_path, code_values, text=png_text, encoding=settings.encoding)
    return exr_path, png_path


def display_code_values(rgb: np.ndarray, settings: OutputSettings, space: WorkingSpace) -> np.ndarray:
    """(H, W, 3) scene-linear RGB in ``space`` → PNG code values (uint8/uint16).

    Through the display transform, encoding, optional seeded dither and quantisation that ``settings`` name.
    """
    encoded = to_display(rgb, settings.display, ev=settings.exposure, working_space=space,
                         encoding=settings.encoding, **dict(settings.display_options))
    return quantize(encoded, settings.png_bits, dither_seed=settings.dither_seed)
