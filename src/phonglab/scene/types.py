"""The value objects a scene file becomes: render and output settings, the spectral side, the scene.

Each default is written here, once, at its field; the scene schema (`phonglab.scene.schema`) reads it from
there for the loader and for the JSON Schema.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..geometry.camera import OrthographicCamera, PerspectiveCamera
from ..model.light_model import LightModel
from ..model.materials import Material
from ..spectra import Colorimetry, SpectralLight, SpectralMaterial

__all__ = ["OutputSettings", "RenderSettings", "Scene", "SpectralScene"]


@dataclass(frozen=True)
class RenderSettings:
    """``[render]``: picture size, supersampling, light model, background and working space.

    Parameters
    ----------
    colour_space
        Canonical name of the working colour space (the loader's default is `Colorimetry`'s).
    width, height
        Picture size in pixels.
    samples
        n: n × n stratified samples per pixel.
    model_name
        The light model preset the settings start from, ``"slides"`` or ``"opengl"``.
    model
        The light model with the scene's changes to the preset applied.
    background
        Radiance where no object is hit, linear RGB in the working space.
    mode
        ``"rgb"``, or ``"spectral"``: colours are sampled spectra (`Scene.spectral`).
    """

    colour_space: str
    width: int = 640
    height: int = 360
    samples: int = 2
    model_name: str = "slides"
    model: LightModel = LightModel()
    background: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mode: str = "rgb"


@dataclass(frozen=True)
class SpectralScene:
    """The spectral side of a ``mode = "spectral"`` scene, parallel to `Scene`'s RGB stand-ins.

    Parameters
    ----------
    colorimetry
        The grid, observer, working space, white and upsampling.
    materials, lights
        In the order of `Scene.materials` and `Scene.lights`.
    global_ambient
        A `Spectrum` or a linear RGB triple.
    """

    colorimetry: Colorimetry
    materials: tuple[SpectralMaterial, ...]
    lights: tuple[SpectralLight, ...]
    global_ambient: object


@dataclass(frozen=True)
class OutputSettings:
    """``[output]``: what the output files are called and how the PNG is made from the radiance.

    Parameters
    ----------
    name
        Base name of the output files (a plain file name).
    exr_half
        Write half floats (values beyond ±65504 are clamped) instead of 32-bit floats.
    exr_compression
        OpenEXR compression.
    aovs
        Whether a render writes the AOV layers (`phonglab.render.RenderResult.aovs`) into the EXR.
    aov_layout
        Where the AOV layers go when a render writes them: ``"layers"``, channels of the one part beside
        R, G, B, A; ``"parts"``, a second part ``aovs`` after the ``beauty`` part (R, G, B, A), so a reader
        of the picture alone does not decode them.
    png_bits
        8 or 16 bits per channel.
    exposure
        Exposure of the PNG in EV (stops).
    display
        Display transform of the PNG (``phonglab displays`` lists them).
    encoding
        PNG encoding: ``srgb`` (piecewise sRGB curve), ``gamma2.2``, ``display-p3``.
    dither_seed
        Seed of the dither added before quantisation (same seed, same bytes), or ``None`` for none.
    display_options
        The display's own options as (name, value) pairs (``white``, ``ocio_config``, ``ocio_display``,
        ``ocio_view``).
    """

    name: str = "render"
    exr_half: bool = False
    exr_compression: str = "zip"
    aovs: bool = False
    aov_layout: str = "layers"
    png_bits: int = 8
    exposure: float = 0.0
    display: str = "clip"
    encoding: str = "srgb"
    dither_seed: int | None = None
    display_options: tuple[tuple[str, object], ...] = ()


@dataclass(frozen=True)
class Scene:
    """A validated scene.

    Materials and lights are in RGB; where the file gives spectra they are the spectra's working-space
    colours (the naive RGB render), and in spectral mode ``spectral`` holds the spectra themselves.

    Parameters
    ----------
    render, camera, output
        The ``[render]``, ``[camera]`` and ``[output]`` tables.
    materials
        ((name, `Material`), …) in file order; objects refer to them by index.
    lights
        The light objects in file order.
    objects
        The shapes, carrying indices into ``materials``.
    source
        The scene file, or ``None`` for a dict.
    sha256
        Hex digest of the file (of the canonical dict for a dict).
    spectral
        The spectral side in spectral mode, else ``None``.
    """

    render: RenderSettings
    camera: PerspectiveCamera | OrthographicCamera
    materials: tuple[tuple[str, Material], ...]
    lights: tuple[Any, ...]
    objects: tuple[Any, ...]
    output: OutputSettings
    source: Path | None
    sha256: str
    spectral: SpectralScene | None = None
