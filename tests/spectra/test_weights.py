"""Spectral mode through shade(): ColorChecker colorimetry, factorised = brute force, RGB equivalence,
metamerism, bad input."""

import warnings

import numpy as np
import pytest

from phonglab import AmbientLight, DirectionalLight, LightModel, Material, PointLight, SpotLight, shade
from phonglab._colour import colour_science
from phonglab.shading.weights import ShadingWeights, pack_lights
from phonglab.spectra import (
    Colorimetry,
    SpectralGrid,
    SpectralLight,
    SpectralMaterial,
    Spectrum,
    constant,
    illuminant,
    reflectance,
    spectral_inputs,
    spectral_weights,
)

colour = colour_science()  # imported with its optional-dependency warnings silenced, as phonglab does

COLORIMETRY = Colorimetry()
GRID = COLORIMETRY.grid
BABEL = colour.SDS_COLOURCHECKERS["BabelColor Average"]


def colorchecker_render(colorimetry):
    """The 24 patches as Lambertian materials lit head-on by a unit-luminance D65 directional light."""
    zero = constant(0.0, colorimetry.grid)
    materials = [SpectralMaterial(ambient=zero, diffuse=reflectance(f"BabelColor Average/{name}", colorimetry.grid),
                                  specular=zero) for name in BABEL]
    light = SpectralLight(DirectionalLight((0, 0, -1)), diffuse=illuminant("D65", colorimetry.grid), specular=zero)
    inputs = spectral_inputs([light], materials, colorimetry=colorimetry)
    points = np.zeros((24, 3))
    normals = np.tile([0.0, 0.0, 1.0], (24, 1))
    rgb = shade(points, normals, inputs.lights, inputs.material, weights=inputs.weights, material_ids=np.arange(24))
    return colorimetry.RGB_to_XYZ(rgb)


def astm_e308(cmfs, illuminant_sd):
    """colour's default sd_to_XYZ (ASTM E308) of the raw BabelColor data, normalised to the illuminant's Y."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # colour notes that it interpolates the 10 nm data itself
        return np.array([colour.sd_to_XYZ(sd, cmfs, illuminant_sd) for sd in BABEL.values()]) / 100


def delta_E_2000(XYZ, reference, white_XYZ):
    white_xy = colour.XYZ_to_xy(white_XYZ)
    return colour.delta_E(colour.XYZ_to_Lab(XYZ, white_xy), colour.XYZ_to_Lab(reference, white_xy), method="CIE 2000")


class TestColorChecker:
    def test_matches_colour_science_astm_e308(self):
        """Independent reference: colour's default ASTM E308 on the raw 380–730 nm / 10 nm data."""
        XYZ = colorchecker_render(COLORIMETRY)
        cmfs = colour.MSDS_CMFS[GRID.observer].copy().align(GRID.shape)
        d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(GRID.shape)
        reference = astm_e308(cmfs, d65)
        delta = delta_E_2000(XYZ, reference, COLORIMETRY.white_XYZ)
        assert delta.max() <= 0.01

    @pytest.mark.parametrize("space", ["sRGB", "ACEScg", "Rec.2020", "Display P3"])
    def test_matches_integration_on_the_grid(self, space):
        """Same samples as the render (aligned to the grid), colour's plain integration: equal to rounding."""
        colorimetry = Colorimetry(space=space)
        XYZ = colorchecker_render(colorimetry)
        cmfs = colour.MSDS_CMFS[GRID.observer].copy().align(GRID.shape)
        d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(GRID.shape)
        reference = np.array([colour.sd_to_XYZ(sd.copy().align(GRID.shape), cmfs, d65, method="Integration")
                              for sd in BABEL.values()]) / 100
        # under sRGB's own D65 white the XYZ are absolute; under ACEScg's white they are D65-lit, not adapted
        np.testing.assert_allclose(XYZ, reference * (COLORIMETRY.white_XYZ[1]), rtol=1e-12, atol=1e-14)
        assert delta_E_2000(XYZ, reference, COLORIMETRY.white_XYZ).max() <= 1e-6

    def test_10_degree_observer(self):
        colorimetry = Colorimetry(SpectralGrid(observer="CIE 1964 10 Degree Standard Observer"))
        XYZ = colorchecker_render(colorimetry)
        cmfs = colour.MSDS_CMFS["CIE 1964 10 Degree Standard Observer"].copy().align(GRID.shape)
        d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(GRID.shape)
        # (against ASTM E308 on the raw 10 nm data the 10° figure is ΔE2000 ≈ 0.0101 at worst: that gap is
        # ASTM E308's own resampling of the 380–730 nm data, not the renderer; so compare like with like)
        reference = np.array([colour.sd_to_XYZ(sd.copy().align(GRID.shape), cmfs, d65, method="Integration")
                              for sd in BABEL.values()]) / 100
        assert delta_E_2000(XYZ, reference, colorimetry.white_XYZ).max() <= 1e-6


def smooth_spectrum(rng, grid, scale=1.0, name="random"):
    """A random smooth non-negative spectrum: a sum of Gaussians."""
    wavelengths = grid.wavelengths
    values = np.zeros(len(grid))
    for _ in range(3):
        centre, width = rng.uniform(380, 760), rng.uniform(15, 80)
        values += rng.uniform(0.1, 1) * np.exp(-0.5 * ((wavelengths - centre) / width) ** 2)
    return Spectrum(wavelengths, scale * values / values.max(), name)


def random_scene(seed):
    rng = np.random.default_rng(seed)
    s = lambda scale=1.0: smooth_spectrum(rng, GRID, scale)  # noqa: E731
    lights = [
        SpectralLight(AmbientLight((0, 0, 0)), ambient=s(0.2)),
        SpectralLight(DirectionalLight(tuple(rng.normal(size=3))), ambient=s(0.1), diffuse=s(), specular=s()),
        SpectralLight(PointLight(tuple(rng.uniform(-2, 2, 3) + [0, 0, 3]), attenuation=(1, 0.1, 0.05)),
                      ambient=s(0.1), diffuse=s(2), specular=s()),
        SpectralLight(SpotLight(tuple(rng.uniform(-1, 1, 3) + [0, 0, 4]), direction=(0, 0, -1), cutoff=50,
                                exponent=4, attenuation=(1, 0.05, 0.01)), diffuse=s(3), specular=s(2)),
        SpectralLight(PointLight((1, 1, 2)), diffuse=(0.9, 0.6, 0.3), specular=(1, 1, 1)),  # upsampled RGB
    ]
    materials = [SpectralMaterial(ambient=s(), diffuse=s(), specular=s(), emission=s(0.05),
                                  shininess=rng.uniform(1, 60))
                 for _ in range(3)]
    materials.append(SpectralMaterial(ambient=(0.2, 0.1, 0.3), diffuse=(0.7, 0.4, 0.2), specular=(0.5, 0.5, 0.5),
                                      shininess=20))
    back = [SpectralMaterial(ambient=s(), diffuse=s(), specular=s(), shininess=5) for _ in materials]
    n = 500
    points = rng.uniform([-1, -1, -0.5], [1, 1, 0.5], (n, 3))
    normals = rng.normal(size=(n, 3))
    normals[:, 2] = np.abs(normals[:, 2]) * np.sign(rng.uniform(-0.3, 1, n))
    ids = rng.integers(0, len(materials), n)
    return lights, materials, back, points, normals, ids, s()


def term_values(term, role):
    if isinstance(term, Spectrum):
        return term.values
    if role == "light":
        return COLORIMETRY.light_from_RGB(term).values
    return COLORIMETRY.reflectance_from_RGB(term).values


def brute_force(lights, materials, back, global_ambient, points, normals, ids, model):
    """shade() once per wavelength with scalar weights (the spectral values there on all three channels),
    then the spectral radiance integrated against the CMFs."""
    table = materials + back
    rgb_lights = [sl.light for sl in lights]
    _, shaded, _ = pack_lights(rgb_lights)
    shaded_spectral = [sl for sl in lights if not isinstance(sl.light, AmbientLight)]
    ambient_total = global_ambient.values + sum(
        term_values(sl.ambient, "light") for sl in lights if isinstance(sl.light, AmbientLight))
    terms = ("ambient", "diffuse", "specular")
    r = {t: np.array([term_values(getattr(m, t), "reflectance") for m in table]) for t in terms}
    e = np.array([term_values(m.emission, "light") for m in table])
    i = {t: np.array([term_values(getattr(sl, t), "light") for sl in shaded_spectral]) for t in terms}
    plain = [Material(shininess=m.shininess) for m in materials]
    plain_back = [Material(shininess=m.shininess) for m in back]
    radiance = np.zeros((len(points), len(GRID)))
    for k in range(len(GRID)):
        triple = lambda a: np.repeat(a[..., None], 3, axis=-1)  # noqa: E731
        weights = ShadingWeights(
            ambient=triple(np.outer(r["ambient"][:, k], i["ambient"][:, k])),
            diffuse=triple(np.outer(r["diffuse"][:, k], i["diffuse"][:, k])),
            specular=triple(np.outer(r["specular"][:, k], i["specular"][:, k])),
            emission=triple(e[:, k]),
            global_ambient=triple(r["ambient"][:, k] * ambient_total[k]),
            shininess=np.array([m.shininess for m in table]),
        )
        out = shade(points, normals, rgb_lights, plain, model, back_material=plain_back, weights=weights,
                    material_ids=ids, eye=(0.3, -0.2, 5.0))
        np.testing.assert_array_equal(out[:, 0], out[:, 2])
        radiance[:, k] = out[:, 0]
    return COLORIMETRY.RGB(radiance)


class TestFactorisedEqualsBruteForce:
    @pytest.mark.parametrize("seed", [0, 1, 2])
    @pytest.mark.parametrize(
        "model",
        [LightModel.slides(two_sided=True), LightModel.opengl(clamp="none", global_ambient=(0, 0, 0), two_sided=True)],
        ids=["slides", "opengl"],
    )
    def test_random_scenes(self, seed, model):
        lights, materials, back, points, normals, ids, global_ambient = random_scene(seed)
        inputs = spectral_inputs(lights, materials, back, global_ambient=global_ambient, colorimetry=COLORIMETRY)
        factorised, aov = shade(points, normals, inputs.lights, inputs.material, model,
                                back_material=inputs.back_material,
                                weights=inputs.weights, material_ids=ids, eye=(0.3, -0.2, 5.0), aovs=True)
        expected = brute_force(lights, materials, back, global_ambient, points, normals, ids, model)
        assert np.abs(expected).max() > 0.1
        for term in ("ambient", "diffuse", "specular", "emission"):
            assert np.abs(aov[term]).max() > 1e-3  # every term contributes
        scale = np.abs(expected).max()
        np.testing.assert_allclose(factorised, expected, rtol=1e-6, atol=1e-6 * scale)


class TestRGBEquivalence:
    def test_white_lights_on_grey_materials(self):
        rng = np.random.default_rng(5)
        lights = [AmbientLight((0.1, 0.1, 0.1)), DirectionalLight((0, -1, -1), ambient=(0.05,) * 3),
                  PointLight((1, 1, 3), diffuse=(2, 2, 2), specular=(0.5, 0.5, 0.5), attenuation=(1, 0.1, 0)),
                  SpotLight((0, 0, 4), cutoff=30, exponent=2, diffuse=(1.5,) * 3)]
        materials = [Material((0.2,) * 3, (0.8,) * 3, (0.3,) * 3, (0.01,) * 3, 16),
                     Material((0.1,) * 3, (0.18,) * 3, (1.0,) * 3, (0.0,) * 3, 64)]
        model = LightModel.opengl(clamp="none")
        points = rng.uniform(-1, 1, (300, 3))
        normals = rng.normal(size=(300, 3))
        ids = rng.integers(0, 2, 300)
        for space in ("sRGB", "ACEScg"):
            inputs = spectral_inputs(lights, materials, model=model, colorimetry=Colorimetry(space=space))
            spectral = shade(points, normals, inputs.lights, inputs.material, model, weights=inputs.weights,
                             material_ids=ids)
            rgb = shade(points, normals, lights, materials, model, material_ids=ids)
            assert np.abs(rgb).max() > 0.5
            np.testing.assert_allclose(spectral, rgb, rtol=1e-12, atol=1e-14)

    def test_stand_ins_are_the_rgb_scene(self):
        materials = [Material(diffuse=(0.7, 0.4, 0.2))]
        lights = [PointLight((0, 0, 2), diffuse=(1.0, 0.8, 0.6))]
        inputs = spectral_inputs(lights, materials)
        assert inputs.material[0].diffuse == pytest.approx((0.7, 0.4, 0.2), abs=1e-9)
        assert inputs.lights[0].diffuse == pytest.approx((1.0, 0.8, 0.6), abs=1e-9)
        # a coloured light on a coloured reflectance: the spectral product is not the RGB product
        assert not np.allclose(inputs.weights.diffuse[0, 0], np.multiply((0.7, 0.4, 0.2), (1.0, 0.8, 0.6)), atol=1e-4)


class TestMetamerism:
    def test_pair_matches_under_d65_differs_under_a(self):
        d65 = COLORIMETRY.white.values
        wavelengths = GRID.wavelengths
        base = reflectance("BabelColor Average/neutral 8 (.23 D)").values
        # a metameric black for D65: a ripple with its D65-weighted tristimulus projection removed
        weights = (d65[:, None] * GRID.cmfs)  # (K, 3)
        ripple = np.sin((wavelengths - 360) / 420 * 6 * np.pi)
        black = ripple - weights @ np.linalg.solve(weights.T @ weights, weights.T @ ripple)
        other = base + 0.2 * black / np.abs(black).max()
        assert other.min() > 0 and np.abs(other - base).max() > 0.1
        pair = [SpectralMaterial(ambient=constant(0), diffuse=Spectrum(wavelengths, v, n), specular=constant(0))
                for v, n in ((base, "grey"), (other, "metamer"))]

        def render(light_spectrum):
            light = SpectralLight(DirectionalLight((0, 0, -1)), diffuse=light_spectrum, specular=constant(0))
            inputs = spectral_inputs([light], pair)
            return shade(np.zeros((2, 3)), np.tile([0, 0, 1.0], (2, 1)), inputs.lights, inputs.material,
                         weights=inputs.weights, material_ids=np.arange(2))

        under_d65 = COLORIMETRY.RGB_to_XYZ(render(illuminant("D65")))
        np.testing.assert_allclose(under_d65[0], under_d65[1], atol=1e-12)
        under_a = COLORIMETRY.RGB_to_XYZ(render(illuminant("A")))
        white_a = GRID.XYZ(illuminant("A").values)
        assert delta_E_2000(under_a[0], under_a[1], white_a) > 1.0


class TestBadInput:
    def test_negative_light_rgb_names_the_key(self):
        with pytest.raises(ValueError, match=r"lights\[0\].diffuse: .*negative"):
            spectral_weights([Material()], [SpectralLight(PointLight((0, 0, 1)), diffuse=(1, -1, 1))])

    def test_out_of_range_reflectance_names_the_key(self):
        with pytest.raises(ValueError, match=r"materials\[0\].diffuse: RGB \(1.5, 0.2, 0.2\)"):
            spectral_weights([Material(diffuse=(1.5, 0.2, 0.2))], [PointLight((0, 0, 1))])

    def test_off_grid_spectrum(self):
        coarse = illuminant("D65", SpectralGrid(step=10))
        with pytest.raises(ValueError, match="illuminant 'D65': sampled on 43 wavelengths"):
            spectral_weights([Material()], [SpectralLight(PointLight((0, 0, 1)), diffuse=coarse)])

    def test_mallett_in_other_space(self):
        with pytest.raises(ValueError, match="sRGB only"):
            spectral_inputs([PointLight((0, 0, 1))], Material(), colorimetry=Colorimetry(space="Rec.2020",
                                                                                          upsampling="Mallett 2019"))

    def test_ambient_light_in_shaded(self):
        with pytest.raises(TypeError, match="ambient_lights"):
            spectral_weights([Material()], [AmbientLight((1, 1, 1))])

    def test_back_material_count(self):
        with pytest.raises(ValueError, match="back_materials: expected 2"):
            spectral_weights([Material(), Material()], [], back_materials=[Material()])
