"""Write a render's files: ``<name>.exr`` (scene-linear, unclamped) and ``<name>.png`` (display-encoded).

``<name>.exr`` holds the scene-linear, unclamped RGB premultiplied by the coverage ``A`` (over nothing; the
background colour is named by ``phonglab:background`` and composited under it on the way to the PNG), the AOV
layers asked for (``parts``: in a second part), the camera as OpenEXR's ``worldToCamera`` and ``worldToNDC``,
and its colour space: ``colorInteropID`` (the OCIO/OpenImageIO interop ID, e.g. ``lin_rec709_scene``) and
``chromaticities``.
``<name>.png`` holds the display-encoded code values, tagged by `phonglab.io.png.write_png` from its encoding
(``cICP`` and the classic chunks). Both carry the same provenance under keys of one namespace
(`phonglab.metadata.METADATA_KEYS`: ``phonglab:version``, ``phonglab:scene_sha256``…); the PNG adds how
it was displayed.
The two files are renamed into place together, after both are complete, or not at all.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import __version__
from .display import quantize, to_display
from .display.composite import background_attribute
from .geometry.camera import exr_world_to_camera, exr_world_to_ndc
from .io.atomic import atomic_files
from .io.exr import write_exr
from .io.png import write_png
from .metadata import display_metadata, metadata
from .render import AOV_LAYERS, RenderResult
from .scene.load import OutputSettings, Scene
from .spaces import WorkingSpace, working_space

__all__ = ["DATA_LAYERS", "output_paths", "provenance", "write_outputs"]

DATA_LAYERS = ("N", "P", "Z")
"""AOV layers that hold data, not colour: stored as float32 even in a half-float EXR."""


def provenance(scene: Scene) -> dict[str, str]:
    """The metadata describing how a picture of ``scene`` was made (namespaced keys)."""
    settings = scene.render
    return metadata(
        version=__version__,
        scene=scene.source.name if scene.source is not None else "<dict>",
        scene_sha256=scene.sha256,
        model=settings.model_name,
        model_flags=json.dumps(settings.model.flags, sort_keys=True),
        samples_per_pixel=str(settings.samples**2),
        working_space=working_space(settings.colour_space).name,
        mode=settings.mode,
    )


def output_paths(scene: Scene, outdir: Path) -> tuple[Path, Path]:
    """The EXR and PNG paths a render of ``scene`` writes in ``outdir``."""
    return outdir / f"{scene.output.name}.exr", outdir / f"{scene.output.name}.png"


def write_outputs(scene: Scene, result: RenderResult, outdir: str | Path) -> tuple[Path, Path]:
    """Write ``result`` as EXR (with its AOV layers) and PNG (through the scene's display transform).

    The PNG's default display is the GL look: exposure, clamp, sRGB.
    The EXR is in the working space (its ``colorInteropID`` and ``chromaticities`` say which); the display
    transform converts to the display's primaries (Bradford adaptation where the whites differ). Both files
    are written to temporary names and renamed into place together; if either fails, neither is, and an
    output folder this call created is removed again.

    Returns the two paths. ``outdir`` is created if needed.
    """
    outdir = Path(outdir)
    exr_path, png_path = output_paths(scene, outdir)
    attributes = provenance(scene)
    settings = scene.output
    space = working_space(scene.render.colour_space)
    code_values = display_code_values(result.over_background(), settings, space)  # may reject an OCIO view first
    layers = {"A": (result.alpha, None),
              **{name: (np.asarray(array), AOV_LAYERS[name]) for name, array in result.aovs.items()}}
    exr_attributes = {**attributes, **background_attribute(result.background)}
    matrices = {"worldToCamera": exr_world_to_camera(scene.camera),
                "worldToNDC": exr_world_to_ndc(scene.camera, scene.render.width, scene.render.height)}
    png_text = {**attributes, **display_metadata(settings.display, settings.encoding, settings.exposure)}

    def exr(tmp: Path) -> None:
        write_exr(tmp, result.rgb, half=settings.exr_half, compression=settings.exr_compression,
                  chromaticities=space.chromaticities, interop_id=space.interop_id, attributes=exr_attributes,
                  matrices=matrices, layers=layers, float_layers=DATA_LAYERS, parts=settings.aov_layout == "parts")

    def png(tmp: Path) -> None:
        write_png(tmp, code_values, text=png_text, encoding=settings.encoding)

    written = atomic_files(outdir, {exr_path.name: exr, png_path.name: png})
    return written[exr_path.name], written[png_path.name]


def display_code_values(rgb: np.ndarray, settings: OutputSettings, space: WorkingSpace) -> np.ndarray:
    """(H, W, 3) scene-linear RGB in ``space`` → PNG code values (uint8/uint16).

    Through the display transform, encoding, optional seeded dither and quantisation that ``settings`` name.
    """
    encoded = to_display(rgb, settings.display, ev=settings.exposure, working_space=space,
                         encoding=settings.encoding, **dict(settings.display_options))
    return quantize(encoded, settings.png_bits, dither_seed=settings.dither_seed)
