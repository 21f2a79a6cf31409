"""How wrong is RGB multiplication for a scene? Render it in RGB and in spectral mode and compare (ΔE2000).

The RGB render uses the scene's naive RGB stand-ins (each spectrum's working-space colour, multiplied
channel by channel); the spectral render integrates each (material, light, term) product spectrum. Both are
converted to CIELAB relative to the working space's white (Y = 1 for the slides' unit white, so HDR values
give L* > 100) and compared with CIE ΔE2000 per pixel.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..display import quantize, to_display
from ..io.atomic import atomic_files
from ..io.exr import write_exr
from ..io.png import write_png
from ..metadata import metadata
from ..output import provenance
from ..render import render
from ..scene.load import Scene, SceneError
from ..spaces import working_space
from .contact import Panel, contact_sheet, false_colour, scale_legend
from .difference import delta_e2000_linear

__all__ = ["rgb_vs_spectral", "write_rgb_vs_spectral"]


def _statistics(delta_e: np.ndarray) -> dict[str, float]:
    return {
        "mean": float(delta_e.mean()),
        "p95": float(np.percentile(delta_e, 95)),
        "max": float(delta_e.max()),
        "fraction_above_1": float((delta_e > 1.0).mean()),
    }


def rgb_vs_spectral(scene: Scene) -> dict[str, object]:
    """Render ``scene`` (which must be ``mode = "spectral"``) both ways.

    Returns
    -------
    dict
        ``rgb`` and ``spectral``: (H, W, 3) float32 renders; ``delta_e``: (H, W) ΔE2000; ``statistics``:
        mean, 95th percentile, maximum and the fraction of pixels above ΔE 1.
    """
    if scene.spectral is None:
        raise SceneError(f"{scene.source.name if scene.source else '<scene>'}: render.mode: the RGB vs "
                         "spectral comparison needs a spectral scene (mode = \"spectral\")")
    rgb_scene = dataclasses.replace(scene, spectral=None,
                                    render=dataclasses.replace(scene.render, mode="rgb"))
    rgb = render(rgb_scene).over_background()
    spectral = render(scene).over_background()
    delta_e = delta_e2000_linear(rgb, spectral, scene.render.colour_space)
    return {"rgb": rgb, "spectral": spectral, "delta_e": delta_e, "statistics": _statistics(delta_e)}


def _panel_image(rgb: np.ndarray, scene: Scene) -> np.ndarray:
    output = scene.output
    encoded = to_display(rgb, output.display, ev=output.exposure, working_space=scene.render.colour_space,
                         **dict(output.display_options))
    return quantize(encoded, 8)


def write_rgb_vs_spectral(scene: Scene, outdir: str | Path) -> dict[str, Path]:
    """Write the RGB vs spectral comparison of ``scene`` into ``outdir``, all four files or none.

    The files are ``rgb.exr``, ``spectral.exr``, ``delta_e.png`` (RGB | spectral | ΔE2000 map with a colour
    bar) and ``delta_e.json`` (statistics and settings); everything is computed first.
    """
    result = rgb_vs_spectral(scene)
    delta_e = result["delta_e"]
    top = max(1.0, float(np.ceil(np.percentile(delta_e, 99.5))))
    heatmap = false_colour(np.clip(delta_e / top, 0.0, 1.0))
    sheet = contact_sheet([
        Panel("RGB (channel products)", _panel_image(result["rgb"], scene)),
        Panel("spectral", _panel_image(result["spectral"], scene)),
        Panel("dE2000", heatmap, legend=lambda width: scale_legend(width, top, "CIE dE2000")),
    ])
    space = working_space(scene.render.colour_space)
    report = {
        "scene": scene.source.name if scene.source else "<dict>",
        "scene_sha256": scene.sha256,
        "working_space": space.name,
        "observer": scene.spectral.colorimetry.grid.observer,
        "wavelengths_nm": [float(scene.spectral.colorimetry.grid.start), float(scene.spectral.colorimetry.grid.end),
                           float(scene.spectral.colorimetry.grid.step)],
        "upsampling": scene.spectral.colorimetry.upsampling,
        "delta_e2000": result["statistics"],
        "colour_bar_max": top,
    }
    report_json = json.dumps(report, indent=2) + "\n"

    def exr(mode: str) -> Callable[[Path], None]:
        return lambda tmp: write_exr(tmp, result[mode], chromaticities=space.chromaticities,
                                     interop_id=space.interop_id, attributes={**provenance(scene),
                                                                              **metadata(mode=mode)})

    return atomic_files(outdir, {
        "rgb.exr": exr("rgb"),
        "spectral.exr": exr("spectral"),
        "delta_e.png": lambda tmp: write_png(tmp, sheet, text=provenance(scene)),
        "delta_e.json": lambda tmp: tmp.write_text(report_json, encoding="utf-8"),
    })
