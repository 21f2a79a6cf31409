"""How wrong is RGB multiplication for a scene? Render it in RGB and in spectral mode and compare (ΔE2000).

The RGB render uses the scene's naive RGB stand-ins (each spectrum's working-space colour, multiplied
channel by channel); the spectral render integrates each (material, light, term) product spectrum. Both are
converted to CIELAB relative to the working space's white (Y = 1 for the slides' unit white, so HDR values
give L* > 100) and compared with CIE ΔE2000 per pixel.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from pathlib import Path

import numpy as np

from ..io.atomic import atomic_output
from ..spaces import working_space
from .contact import Panel, contact_sheet, false_colour, scale_legend
from ..display.transforms import quantize, to_display
from ..io.exr import write_exr
from ..io.png import write_png
from ..render import render
from ..scene.load import Scene, SceneError

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message=".*related API features are not available")
    import colour

__all__ = ["rgb_vs_spectral", "write_rgb_vs_spectral", "delta_e_map"]


def delta_e_map(rgb_a: np.ndarray, rgb_b: np.ndarray, space_name: str) -> np.ndarray:
    """(H, W) CIE ΔE2000 between two (H, W, 3) scene-linear images in working space ``space_name``."""
    space = working_space(space_name)
    labs = []
    for rgb in (rgb_a, rgb_b):
        XYZ = space.RGB_to_XYZ(np.maximum(np.asarray(rgb, dtype=np.float64), 0.0))
        labs.append(colour.XYZ_to_Lab(XYZ, space.whitepoint))
    return np.asarray(colour.delta_E(labs[0], labs[1], method="CIE 2000"), dtype=np.float64)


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
    rgb = render(rgb_scene).rgb
    spectral = render(scene).rgb
    delta_e = delta_e_map(rgb, spectral, scene.render.colour_space)
    return {"rgb": rgb, "spectral": spectral, "delta_e": delta_e, "statistics": _statistics(delta_e)}


def _panel_image(rgb: np.ndarray, scene: Scene) -> np.ndarray:
    output = scene.output
    encoded = to_display(rgb, output.display, ev=output.exposure, working_space=scene.render.colour_space,
                         **dict(output.display_options))
    return quantize(encoded, 8)


def write_rgb_vs_spectral(scene: Scene, outdir: str | Path) -> dict[str, Path]:
    """Write ``rgb.exr``, ``spectral.exr``, ``delta_e.png`` (RGB | spectral | ΔE2000 map with a colour bar)
    and ``delta_e.json`` (statistics and settings) into ``outdir``; everything is computed first."""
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
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = {name: outdir / name for name in ("rgb.exr", "spectral.exr", "delta_e.png", "delta_e.json")}
    for name in ("rgb", "spectral"):
        write_exr(paths[f"{name}.exr"], result[name], chromaticities=space.chromaticities,
                  colour_space=space.exr_name, attributes={"mode": name, "scene_sha256": scene.sha256})
    write_png(paths["delta_e.png"], sheet, text={"scene_sha256": scene.sha256})
    with atomic_output(paths["delta_e.json"]) as tmp:
        tmp.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    return paths
