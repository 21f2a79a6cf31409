"""The value objects a scene file becomes: render and output settings, the spectral side, the scene.

Each default is written here, once, at its field; the scene schema (`phonglab.scene.schema`) reads it from
there for the loader and for the JSON Schema.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError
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
        Canonical name of the working colour space (the loader's default is `Colorimetry`'s, sRGB).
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

    colour_space: str = "sRGB"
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
    """A validated scene: what a scene file becomes, or a scene built in code from the same value objects.

    Materials and lights are in RGB; where the file gives spectra they are the spectra's working-space
    colours (the naive RGB render), and in spectral mode ``spectral`` holds the spectra themselves.

    Parameters
    ----------
    camera
        The ``[camera]`` table: a `PerspectiveCamera` or an `OrthographicCamera`.
    materials
        ((name, `Material`), …) in file order (a ``{name: Material}`` dict is taken too); objects refer to
        them by index.
    lights
        The light objects in file order.
    objects
        The shapes, carrying indices into ``materials``.
    render, output
        The ``[render]`` and ``[output]`` tables (default: their defaults).
    source
        The scene file, or ``None`` for a dict or a scene built in code.
    sha256
        Hex digest of the file, of the canonical dict for a dict; for a scene built in code, that of its
        `to_dict` (as `phonglab.scene.scene_from_dict` of it records).
    spectral
        The spectral side in spectral mode, else ``None``.

    Raises
    ------
    InputError
        For an object whose material index is not one of ``materials`` (keyed ``objects[i].material_id``),
        or a spectral render without its spectral side.
    """

    camera: PerspectiveCamera | OrthographicCamera
    materials: tuple[tuple[str, Material], ...] = ()
    lights: tuple[Any, ...] = ()
    objects: tuple[Any, ...] = ()
    render: RenderSettings = RenderSettings()
    output: OutputSettings = OutputSettings()
    source: Path | None = None
    sha256: str = ""
    spectral: SpectralScene | None = None

    def __post_init__(self) -> None:
        materials = self.materials.items() if isinstance(self.materials, Mapping) else self.materials
        object.__setattr__(self, "materials", tuple((str(name), material) for name, material in materials))
        object.__setattr__(self, "lights", tuple(self.lights))
        object.__setattr__(self, "objects", tuple(self.objects))
        for index, shape in enumerate(self.objects):
            for key, least in (("material_id", 0), ("back_material_id", -1)):
                if not least <= getattr(shape, key) < len(self.materials):
                    raise InputError(f"must index the scene's {len(self.materials)} materials",
                                     key=f"objects[{index}].{key}", value=getattr(shape, key))
        if self.render.mode == "spectral" and self.spectral is None:
            raise InputError("a spectral render needs the scene's spectral side (Scene.spectral)", key="render.mode",
                             value=self.render.mode)
        if not self.sha256:
            from .dump import scene_digest

            object.__setattr__(self, "sha256", scene_digest(self))

    def to_dict(self) -> dict[str, Any]:
        """The scene as a document of nested dicts and lists that the loader reads back to an equal scene.

        Every value is written out (presets resolved, spectra as their samples on the grid); see
        `phonglab.scene.dump.scene_to_dict`.
        """
        from .dump import scene_to_dict

        return scene_to_dict(self)

    def to_toml(self) -> str:
        """The scene as TOML text that `phonglab.scene.load_scene` reads back to an equal scene."""
        from .dump import scene_to_toml

        return scene_to_toml(self)
