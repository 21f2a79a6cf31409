"""Spectral scene objects and the per-term weights they give the kernel.

Phong's geometric factors (n·d, (r·v)^σ, attenuation, spot factor) do not depend on wavelength, so the
spectral radiance at a sample is Σ_terms g_term · R_term(λ) · I_term(λ), and its tristimulus values are
Σ_terms g_term · ∫ R_term(λ) I_term(λ) c̄(λ) dλ: each (material, light, term) product spectrum integrates
*once* to a working-space triple (`spectral_weights`), and the kernel is the RGB kernel.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._validate import as_nonnegative, as_triple
from ..model.light_model import LightModel
from ..model.lights import AmbientLight, DirectionalLight, PointLight, SpotLight
from ..model.materials import Material
from ..shading.weights import ShadingWeights, pack_lights
from .colorimetry import Colorimetry
from .spectrum import Spectrum

__all__ = ["SpectralInputs", "SpectralLight", "SpectralMaterial", "rgb_of", "spectral_inputs", "spectral_weights"]


@dataclass(frozen=True, eq=False)
class SpectralMaterial:
    """A Phong material whose terms are spectra (an RGB triple is upsampled when the weights are built).

    Parameters
    ----------
    ambient, diffuse, specular
        R_a, R_d, R_s: reflectance `Spectrum` (dimensionless) or RGB triple (upsampled as a reflectance).
    emission
        E: `Spectrum` (relative spectral radiance, on the scale of the normalisation above) or RGB triple
        (upsampled as a light).
    shininess
        σ ≥ 0.
    """

    ambient: object = (0.2, 0.2, 0.2)
    diffuse: object = (0.8, 0.8, 0.8)
    specular: object = (0.0, 0.0, 0.0)
    emission: object = (0.0, 0.0, 0.0)
    shininess: float = 0.0

    def __post_init__(self) -> None:
        for name in ("ambient", "diffuse", "specular", "emission"):
            object.__setattr__(self, name, _check_term(getattr(self, name), name))
        object.__setattr__(self, "shininess", as_nonnegative(self.shininess, "shininess"))

    @classmethod
    def from_material(cls, material: Material, **spectra: object) -> SpectralMaterial:
        """``material``'s terms, with the ones named in ``spectra`` replaced."""
        terms = {name: getattr(material, name) for name in ("ambient", "diffuse", "specular", "emission", "shininess")}
        terms.update(spectra)
        return cls(**terms)


@dataclass(frozen=True, eq=False)
class SpectralLight:
    """A light's geometry (an RGB light object) with spectral intensities.

    Parameters
    ----------
    light
        `AmbientLight`, `DirectionalLight`, `PointLight` or `SpotLight`: position, direction, attenuation and
        spot parameters are taken from it.
    ambient, diffuse, specular
        I_a, I_d, I_s as `Spectrum` (relative spectral power, see the normalisation) or RGB triple
        (upsampled as a light); None takes the light's own RGB value. For an `AmbientLight` only ``ambient``
        is used (default: its ``colour``).
    """

    light: object
    ambient: object = None
    diffuse: object = None
    specular: object = None

    def __post_init__(self) -> None:
        if not isinstance(self.light, (AmbientLight, DirectionalLight, PointLight, SpotLight)):
            raise TypeError(f"SpectralLight.light: expected a light, got {self.light!r}")
        for name in ("ambient", "diffuse", "specular"):
            value = getattr(self, name)
            if value is None:
                value = self.light.colour if isinstance(self.light, AmbientLight) and name == "ambient" else (
                    (0.0, 0.0, 0.0) if isinstance(self.light, AmbientLight) else getattr(self.light, name))
            object.__setattr__(self, name, _check_term(value, name))


def _check_term(value: object, name: str) -> object:
    if isinstance(value, Spectrum):
        return value
    return as_triple(value, name)


def _term_values(term: object, colorimetry: Colorimetry, role: str, name: str) -> np.ndarray:
    """(K,) values of a material or light term on the grid; RGB triples upsampled for their ``role``."""
    if isinstance(term, Spectrum):
        return colorimetry.grid.sample(term).values
    try:
        if role == "reflectance":
            return colorimetry.reflectance_from_RGB(term).values
        return colorimetry.light_from_RGB(term).values
    except ValueError as error:
        raise ValueError(f"{name}: {error}") from None


def _as_spectral_material(material: object, index: int) -> SpectralMaterial:
    if isinstance(material, SpectralMaterial):
        return material
    if isinstance(material, Material):
        return SpectralMaterial.from_material(material)
    raise TypeError(f"materials[{index}]: expected a SpectralMaterial or Material, got {material!r}")


def _as_spectral_light(light: object, index: int) -> SpectralLight:
    if isinstance(light, SpectralLight):
        return light
    if isinstance(light, (AmbientLight, DirectionalLight, PointLight, SpotLight)):
        return SpectralLight(light)
    raise TypeError(f"lights[{index}]: expected a SpectralLight or light, got {light!r}")


def _material_spectra(materials: Sequence[SpectralMaterial], colorimetry: Colorimetry, owner: str):
    """(4, M, K) spectra of the ambient, diffuse, specular and emission terms."""
    k = len(colorimetry.grid)
    out = np.zeros((4, len(materials), k))
    for m, material in enumerate(materials):
        for t, (term, role) in enumerate((("ambient", "reflectance"), ("diffuse", "reflectance"),
                                          ("specular", "reflectance"), ("emission", "light"))):
            out[t, m] = _term_values(getattr(material, term), colorimetry, role, f"{owner}[{m}].{term}")
    return out


def _light_spectra(lights: Sequence[SpectralLight], colorimetry: Colorimetry, owner: str):
    """(3, L, K) spectra of the ambient, diffuse and specular intensities."""
    out = np.zeros((3, len(lights), len(colorimetry.grid)))
    for i, light in enumerate(lights):
        for t, term in enumerate(("ambient", "diffuse", "specular")):
            out[t, i] = _term_values(getattr(light, term), colorimetry, "light", f"{owner}[{i}].{term}")
    return out


def spectral_weights(
    materials: Sequence[SpectralMaterial | Material],
    shaded_lights: Sequence[SpectralLight | object],
    ambient_lights: Sequence[SpectralLight | AmbientLight] = (),
    global_ambient: object = (0.0, 0.0, 0.0),
    colorimetry: Colorimetry | None = None,
    back_materials: Sequence[SpectralMaterial | Material] | None = None,
) -> ShadingWeights:
    """The kernel's weights from spectra: each (material, light, term) product spectrum integrated once.

    Parameters
    ----------
    materials
        The M front materials (`SpectralMaterial`; a `Material` is upsampled term by term).
    shaded_lights
        The L non-ambient lights in `pack_lights` order (`SpectralLight`, or a plain light upsampled).
    ambient_lights
        Ambient lights (`SpectralLight` of an `AmbientLight`, or an `AmbientLight`).
    global_ambient
        Global ambient intensity: `Spectrum` or RGB triple (upsampled as a light).
    colorimetry
        Grid, observer, working space, white, adaptation and upsampling; default `Colorimetry()`.
    back_materials
        The back materials, one per front material; default: the front materials (as `shade` does).

    Returns
    -------
    ShadingWeights
        ``ambient``, ``diffuse``, ``specular``: (2M, L, 3) = RGB(R_t,m ⊙ I_t,i); ``emission``: (2M, 3) =
        RGB(E_m); ``global_ambient``: (2M, 3) = RGB(R_a,m ⊙ (G + Σ ambient lights)); ``shininess``: (2M,).
        Rows: the front materials, then the back ones (the layout `shade` expects).
    """
    colorimetry = Colorimetry() if colorimetry is None else colorimetry
    front = [_as_spectral_material(m, i) for i, m in enumerate(materials)]
    back = front if back_materials is None else [_as_spectral_material(m, i) for i, m in enumerate(back_materials)]
    if len(back) != len(front):
        raise ValueError(f"back_materials: expected {len(front)} materials, got {len(back)}")
    table = front + back
    shaded = [_as_spectral_light(light, i) for i, light in enumerate(shaded_lights)]
    for i, light in enumerate(shaded):
        if isinstance(light.light, AmbientLight):
            raise TypeError(f"shaded_lights[{i}]: an AmbientLight belongs in ambient_lights")
    ambient = [_as_spectral_light(light, i) for i, light in enumerate(ambient_lights)]
    for i, light in enumerate(ambient):
        if not isinstance(light.light, AmbientLight):
            raise TypeError(f"ambient_lights[{i}]: expected an AmbientLight, got {light.light!r}")
    r_a, r_d, r_s, emission = _material_spectra(table, colorimetry, "materials")
    i_a, i_d, i_s = _light_spectra(shaded, colorimetry, "lights")
    ambient_total = _term_values(_check_term(global_ambient, "global_ambient"), colorimetry, "light", "global_ambient")
    if ambient:
        ambient_total = ambient_total + _light_spectra(ambient, colorimetry, "ambient_lights")[0].sum(axis=0)
    # one (M, L, K) product per term, integrated against the CMFs: (M, L, K) @ (K, 3) -> (M, L, 3)
    to_rgb = (colorimetry.grid.cmfs / colorimetry.grid.cmfs[:, 1].sum()) @ colorimetry.matrix_XYZ_to_RGB.T
    product = lambda r, i: (r[:, None, :] * i[None, :, :]) @ to_rgb  # noqa: E731
    return ShadingWeights(
        ambient=product(r_a, i_a),
        diffuse=product(r_d, i_d),
        specular=product(r_s, i_s),
        emission=emission @ to_rgb,
        global_ambient=(r_a * ambient_total) @ to_rgb,
        shininess=np.array([m.shininess for m in table], dtype=np.float64),
    )


@dataclass(frozen=True)
class SpectralInputs:
    """What `shade` takes for a spectral scene.

    ``shade(points, normals, inputs.lights, inputs.material, model, back_material=inputs.back_material,
    weights=inputs.weights, material_ids=...)``. ``lights`` and the materials are RGB stand-ins: the geometry
    of the spectral lights, with each spectrum replaced by its working-space colour (on a white reflector,
    for lights; under the scene white, for reflectances). They give the kernel its light table and σ, and
    shading them *without* ``weights`` is the naive RGB render of the same scene.
    """

    lights: list
    material: list
    back_material: list | None
    weights: ShadingWeights


def spectral_inputs(
    lights: Sequence[SpectralLight | object],
    material: SpectralMaterial | Material | Sequence[SpectralMaterial | Material],
    back_material: SpectralMaterial | Material | Sequence[SpectralMaterial | Material] | None = None,
    global_ambient: object = None,
    colorimetry: Colorimetry | None = None,
    model: LightModel | None = None,
) -> SpectralInputs:
    """Convert a spectral scene's lights and materials into `shade(..., weights=...)` inputs.

    Parameters
    ----------
    lights
        `SpectralLight` (or plain lights, upsampled), in any order and mix of types.
    material, back_material
        As for `shade`, with `SpectralMaterial` (or `Material`) entries.
    global_ambient
        `Spectrum` or RGB triple; default: ``model.global_ambient`` (upsampled), or black without a model.
    colorimetry
        Default `Colorimetry()`.
    model
        Only read for the default global ambient.
    """
    colorimetry = Colorimetry() if colorimetry is None else colorimetry
    spectral = [_as_spectral_light(light, i) for i, light in enumerate(lights)]
    table, _, _ = pack_lights([s.light for s in spectral])
    del table
    shaded = [s for s in spectral if not isinstance(s.light, AmbientLight)]
    ambient = [s for s in spectral if isinstance(s.light, AmbientLight)]
    front = [material] if isinstance(material, (SpectralMaterial, Material)) else list(material)
    if back_material is None:
        back = None
    elif isinstance(back_material, (SpectralMaterial, Material)):
        back = [back_material] * len(front)
    else:
        back = list(back_material)
    if global_ambient is None:
        global_ambient = model.global_ambient if model is not None else (0.0, 0.0, 0.0)
    weights = spectral_weights(front, shaded, ambient, global_ambient, colorimetry, back)
    front_s = [_as_spectral_material(m, i) for i, m in enumerate(front)]
    back_s = None if back is None else [_as_spectral_material(m, i) for i, m in enumerate(back)]
    return SpectralInputs(
        lights=[_rgb_light(s, colorimetry) for s in spectral],
        material=[_rgb_material(m, colorimetry) for m in front_s],
        back_material=None if back_s is None else [_rgb_material(m, colorimetry) for m in back_s],
        weights=weights,
    )


def rgb_of(term: object, colorimetry: Colorimetry, role: str) -> tuple[float, float, float]:
    """Return the working-space colour of a term.

    An RGB triple is returned as is; a spectrum is integrated on the grid (a ``"reflectance"`` under the
    scene white, a ``"light"`` on a white reflector).
    """
    if not isinstance(term, Spectrum):
        return term  # type: ignore[return-value]
    values = colorimetry.grid.sample(term).values
    if role == "reflectance":
        values = values * colorimetry.white.values
    return tuple(float(v) for v in colorimetry.RGB(values))  # type: ignore[return-value]


def _rgb_material(material: SpectralMaterial, colorimetry: Colorimetry) -> Material:
    return Material(
        ambient=rgb_of(material.ambient, colorimetry, "reflectance"),
        diffuse=rgb_of(material.diffuse, colorimetry, "reflectance"),
        specular=rgb_of(material.specular, colorimetry, "reflectance"),
        emission=rgb_of(material.emission, colorimetry, "light"),
        shininess=material.shininess,
    )


def _rgb_light(spectral: SpectralLight, colorimetry: Colorimetry):
    light = spectral.light
    if isinstance(light, AmbientLight):
        return light.replace(colour=rgb_of(spectral.ambient, colorimetry, "light"))
    terms = ("ambient", "diffuse", "specular")
    return light.replace(**{t: rgb_of(getattr(spectral, t), colorimetry, "light") for t in terms})
