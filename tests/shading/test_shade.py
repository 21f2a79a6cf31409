"""shade(): the slide model against an independent transcription, analytic cases, shapes and bad input."""

import math

import numpy as np
import pytest

from helpers.slides_reference import shade_sample
from phonglab import (
    AmbientLight,
    DirectionalLight,
    LightModel,
    Material,
    PointLight,
    SpotLight,
    light_from_gl,
    shade,
)

RNG_SEED = 20261213


def random_light(rng, kind):
    colour = lambda: list(rng.uniform(0.0, 1.5, 3))  # noqa: E731
    if kind == "ambient":
        return {"type": "ambient", "colour": colour()}
    light = {"type": kind, "ambient": colour(), "diffuse": colour(), "specular": colour()}
    if kind == "directional":
        light["direction"] = list(rng.normal(size=3))
        return light
    light["position"] = list(rng.uniform(-3, 3, 3))
    light["attenuation"] = [rng.uniform(0.2, 1.5), rng.uniform(0, 0.5), rng.uniform(0, 0.3)]
    if kind == "spot":
        light["direction"] = list(rng.normal(size=3))
        light["cutoff"] = float(rng.choice([rng.uniform(5, 90), 180.0]))
        light["exponent"] = rng.uniform(0, 40)
    return light


def to_package(light):
    kind = light["type"]
    if kind == "ambient":
        return AmbientLight(light["colour"])
    if kind == "directional":
        return DirectionalLight(light["direction"], light["ambient"], light["diffuse"], light["specular"])
    if kind == "point":
        return PointLight(light["position"], light["ambient"], light["diffuse"], light["specular"],
                          light["attenuation"])
    return SpotLight(light["position"], light["direction"], light["cutoff"], light["exponent"],
                     light["attenuation"], light["ambient"], light["diffuse"], light["specular"])


def random_material(rng):
    return {
        "ambient": list(rng.uniform(0, 1, 3)),
        "diffuse": list(rng.uniform(0, 1, 3)),
        "specular": list(rng.uniform(0, 1, 3)),
        "emission": list(rng.uniform(0, 0.3, 3)),
        "shininess": rng.uniform(0, 200),
    }


def random_samples(rng, count):
    points = rng.uniform(-4, 4, (count, 3))
    normals = rng.normal(size=(count, 3))
    return points, normals


class TestAgainstSlideTranscription:
    """≥ 1,000 random samples per light type, relative error ≤ 1e-6 (float64)."""

    @pytest.mark.parametrize("kind", ["ambient", "directional", "point", "spot", "mixed"])
    def test_random_samples(self, kind):
        rng = np.random.default_rng([RNG_SEED, hash(kind) % 1000])
        for _ in range(4):
            kinds = ["ambient", "directional", "point", "spot"] if kind == "mixed" else [kind]
            lights = [random_light(rng, kinds[i % len(kinds)]) for i in range(int(rng.integers(1, 9)))]
            material = random_material(rng)
            global_ambient = list(rng.uniform(0, 0.3, 3))
            eye = list(rng.uniform(-6, 6, 3))
            points, normals = random_samples(rng, 300)
            model = LightModel.slides(global_ambient=global_ambient)
            result = shade(points, normals, [to_package(light) for light in lights], Material(**material),
                           model, eye=eye)
            expected = np.array([shade_sample(list(p), list(n), eye, lights, material, global_ambient)
                                 for p, n in zip(points, normals, strict=True)])
            np.testing.assert_allclose(result, expected, rtol=1e-6, atol=1e-12)

    def test_sixty_four_lights(self):
        rng = np.random.default_rng(RNG_SEED + 64)
        kinds = ["directional", "point", "spot", "ambient"]
        lights = [random_light(rng, kinds[i % 4]) for i in range(64)]
        material = random_material(rng)
        points, normals = random_samples(rng, 1000)
        result = shade(points, normals, [to_package(light) for light in lights], Material(**material))
        expected = np.array([shade_sample(list(p), list(n), [0, 0, 0], lights, material)
                             for p, n in zip(points, normals, strict=True)])
        np.testing.assert_allclose(result, expected, rtol=1e-6, atol=1e-12)

    def test_float32_samples_follow_float64(self):
        rng = np.random.default_rng(RNG_SEED + 32)
        lights = [to_package(random_light(rng, k)) for k in ("directional", "point", "spot", "spot")]
        material = Material(**random_material(rng))
        points, normals = random_samples(rng, 5000)
        exact = shade(points, normals, lights, material)
        single = shade(points.astype(np.float32), normals.astype(np.float32), lights, material)
        assert single.dtype == np.float32
        np.testing.assert_allclose(single, exact, rtol=0, atol=3e-5 * np.maximum(1, np.abs(exact)).max())


def head_on(model=None, **light):
    """A sample at the origin facing +z, lit by one light, seen from (0, 0, 4)."""
    material = Material(ambient=(0.1, 0.2, 0.3), diffuse=(0.4, 0.5, 0.6), specular=(0.7, 0.8, 0.9),
                        shininess=10)
    kind = light.pop("kind", PointLight)
    return shade((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), [kind(**light)], material, model or LightModel.slides(),
                 eye=(0.0, 0.0, 4.0))


class TestAnalyticCases:
    def test_light_head_on(self):
        # d = n = v, r = n: every term at full strength, attenuation 1.
        result = head_on(position=(0, 0, 2), ambient=(1, 1, 1))
        np.testing.assert_allclose(result, [0.1 + 0.4 + 0.7, 0.2 + 0.5 + 0.8, 0.3 + 0.6 + 0.9], rtol=1e-12)

    def test_grazing_light_gives_ambient_only(self):
        result = head_on(position=(3, 0, 0), ambient=(1, 1, 1))
        np.testing.assert_allclose(result, [0.1, 0.2, 0.3], rtol=1e-12)

    def test_light_behind_surface_gives_no_diffuse_or_specular(self):
        result = head_on(position=(0.5, 0, -2), ambient=(1, 1, 1))
        np.testing.assert_allclose(result, [0.1, 0.2, 0.3], rtol=1e-12)

    def test_lambert_cosine(self):
        # light at 60° from the normal, viewer far off the mirror direction (σ = 10 makes specular tiny)
        angle = math.radians(60)
        material = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1), specular=(0, 0, 0))
        result = shade((0.0, 0.0, 0.0), (0.0, 0.0, 1.0),
                       [DirectionalLight((-math.sin(angle), 0, -math.cos(angle)))], material)
        np.testing.assert_allclose(result, [0.5, 0.5, 0.5], rtol=1e-12)

    def test_specular_exponent(self):
        # d at 30° on one side, viewer at 30° on the other side of the mirror direction... r·v = cos 20°
        material = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=7)
        d = (math.sin(math.radians(30)), 0.0, math.cos(math.radians(30)))
        eye = (-math.sin(math.radians(10)) * 5, 0.0, math.cos(math.radians(10)) * 5)
        result = shade((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), [DirectionalLight(tuple(-c for c in d))],
                       material, eye=eye)
        np.testing.assert_allclose(result, [math.cos(math.radians(20)) ** 7] * 3, rtol=1e-12)

    def test_blinn_half_vector(self):
        material = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=5)
        d = (math.sin(math.radians(40)), 0.0, math.cos(math.radians(40)))
        model = LightModel.slides(specular="blinn", local_viewer=False)
        result = shade((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), [DirectionalLight(tuple(-c for c in d))],
                       material, model, view_direction=(0, 0, 1))
        np.testing.assert_allclose(result, [math.cos(math.radians(20)) ** 5] * 3, rtol=1e-12)

    @pytest.mark.parametrize(("attenuation", "factor"), [((2, 0, 0), 1 / 2), ((0, 1, 0), 1 / 3),
                                                         ((0, 0, 1), 1 / 9), ((1, 1, 1), 1 / 13)])
    def test_each_attenuation_term(self, attenuation, factor):
        result = head_on(position=(0, 0, 3), attenuation=attenuation, ambient=(1, 1, 1))
        np.testing.assert_allclose(result, np.array([1.2, 1.5, 1.8]) * factor, rtol=1e-12)

    def test_spot_cone_edge(self):
        # spot at (0, 0, 2) pointing down, cut-off 30°: the cone meets z = 0 at radius 2·tan 30°
        material = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
        spot = SpotLight((0, 0, 2), (0, 0, -1), cutoff=30.0, exponent=2.0)
        edge = 2 * math.tan(math.radians(30))
        points = np.array([[edge * 0.999, 0, 0], [edge * 1.001, 0, 0], [0, 0, 0]])
        normals = np.tile([0.0, 0.0, 1.0], (3, 1))
        result = shade(points, normals, [spot], material)[:, 0]
        cos_in = 2 / math.hypot(2, edge * 0.999)
        assert result[0] == pytest.approx(cos_in**2 * cos_in, rel=1e-12)  # spot · (n·d)
        assert result[1] == 0.0
        assert result[2] == pytest.approx(1.0, rel=1e-12)

    def test_cutoff_180_ignores_exponent(self):
        material = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
        spot = SpotLight((0, 0, 2), (1, 0, 0), cutoff=180.0, exponent=50.0)
        point = PointLight((0, 0, 2))
        sample = ((0.3, 0.1, 0.0), (0.0, 0.0, 1.0))
        np.testing.assert_allclose(shade(*sample, [spot], material), shade(*sample, [point], material),
                                   rtol=1e-15)

    def test_gl_w0_is_directional_w1_is_positional(self):
        material = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
        directional = light_from_gl(position=(0, 0, 1, 0), linear_attenuation=1.0)
        positional = light_from_gl(position=(0, 0, 2, 1), linear_attenuation=1.0)
        sample = ((0.0, 0.0, 0.0), (0.0, 0.6, 0.8))
        assert shade(*sample, [directional], material)[0] == pytest.approx(0.8, rel=1e-12)  # attenuation 1
        assert shade(*sample, [positional], material)[0] == pytest.approx(0.8 / 3, rel=1e-12)  # 1/(1 + 2)

    def test_emission_only(self):
        material = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), emission=(0.25, 2.0, 0.5))
        result = shade(np.zeros((4, 3)), np.tile([0.0, 1.0, 0.0], (4, 1)), [], material)
        np.testing.assert_allclose(result, np.tile([0.25, 2.0, 0.5], (4, 1)))

    def test_ambient_only(self):
        material = Material(ambient=(0.5, 0.25, 1.0), diffuse=(1, 1, 1))
        model = LightModel.slides(global_ambient=(0.2, 0.4, 0.6))
        result = shade((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), [AmbientLight((1.0, 1.0, 2.0))], material, model)
        np.testing.assert_allclose(result, [0.5 * 1.2, 0.25 * 1.4, 1.0 * 2.6], rtol=1e-12)

    def test_unnormalised_normals_are_normalised(self):
        light = [PointLight((1, 2, 3))]
        a = shade((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), light, Material())
        b = shade((0.0, 0.0, 0.0), (0.0, 0.0, 37.5), light, Material())
        np.testing.assert_allclose(a, b, rtol=1e-14)


class TestClampAndAovs:
    def bright(self, model):
        material = Material(ambient=(0, 0, 0), diffuse=(0.9, 0.2, 0.1), specular=(0.8, 0.8, 0.8),
                            emission=(0.3, 0, 0))
        light = PointLight((0, 0, 1), diffuse=(1, 1, 1), specular=(1, 1, 1))
        return shade((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), [light], material, model, eye=(0, 0, 2), aovs=True)

    def test_aovs_sum_to_unclamped_total(self):
        total, aov = self.bright(LightModel.slides())
        np.testing.assert_allclose(sum(aov.values()), total, rtol=1e-12)
        np.testing.assert_allclose(aov["emission"], [0.3, 0, 0])
        np.testing.assert_allclose(aov["diffuse"], [0.9, 0.2, 0.1])
        np.testing.assert_allclose(aov["specular"], [0.8, 0.8, 0.8])

    def test_final_clamp(self):
        total, aov = self.bright(LightModel.slides(clamp="final"))
        np.testing.assert_allclose(total, [1.0, 1.0, 0.9])
        assert sum(aov.values())[0] == pytest.approx(2.0)  # AOVs stay unclamped

    def test_separate_specular_clamps_each_sum(self):
        material = Material(ambient=(0, 0, 0), diffuse=(0.7, 0.2, 0.0), specular=(0.6, 0.6, 0.6))
        light = PointLight((0, 0, 1))
        sample = ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
        single = shade(*sample, [light], material, LightModel.slides(clamp="final"), eye=(0, 0, 2))
        separate = shade(*sample, [light], material, LightModel.slides(clamp="final", separate_specular=True),
                         eye=(0, 0, 2))
        np.testing.assert_allclose(single, [1.0, 0.8, 0.6])
        np.testing.assert_allclose(separate, [1.0, 0.8, 0.6])
        over = Material(ambient=(0, 0, 0), diffuse=(1.5, 0.2, 0.0), specular=(-0.4, 0, 0))
        assert shade(*sample, [light], over, LightModel.slides(clamp="final"), eye=(0, 0, 2))[0] == 1.0
        # separate: clamp(1.5) + clamp(−0.4) = 1 + 0; single: clamp(1.1) = 1; and 0.9 + (−0.4) shows the order
        under = Material(ambient=(0, 0, 0), diffuse=(0.9, 0.2, 0.0), specular=(-0.4, 0, 0))
        model = LightModel.slides(clamp="final", separate_specular=True)
        assert shade(*sample, [light], under, model, eye=(0, 0, 2))[0] == pytest.approx(0.9)
        assert shade(*sample, [light], under, LightModel.slides(clamp="final"), eye=(0, 0, 2))[0] == \
            pytest.approx(0.5)


class TestMaterialsAndSides:
    def test_material_ids_select_materials(self):
        red, blue = Material(diffuse=(1, 0, 0), ambient=(0, 0, 0)), Material(diffuse=(0, 0, 1), ambient=(0, 0, 0))
        points = np.zeros((2, 2, 3))
        normals = np.broadcast_to([0.0, 0.0, 1.0], (2, 2, 3)).copy()
        ids = np.array([[0, 1], [1, 0]])
        result = shade(points, normals, [DirectionalLight((0, 0, -1))], [red, blue], material_ids=ids)
        np.testing.assert_allclose(result[0, 1], [0, 0, 1])
        np.testing.assert_allclose(result[1, 1], [1, 0, 0])

    def test_two_sided_uses_back_material_and_flipped_normal(self):
        front = Material(ambient=(0, 0, 0), diffuse=(1, 0, 0))
        back = Material(ambient=(0, 0, 0), diffuse=(0, 1, 0))
        light = [DirectionalLight((0, 0, 1))]  # travels towards +z: lights the side facing −z
        sample = ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
        one_sided = shade(*sample, light, front, LightModel.slides(), back_material=back, eye=(0, 0, -3))
        two_sided = shade(*sample, light, front, LightModel.slides(two_sided=True), back_material=back,
                          eye=(0, 0, -3))
        np.testing.assert_allclose(one_sided, [0, 0, 0])
        np.testing.assert_allclose(two_sided, [0, 1, 0])
        facing = shade(*sample, light, front, LightModel.slides(two_sided=True), back_material=back,
                       eye=(0, 0, -3), front_facing=np.array(True))
        np.testing.assert_allclose(facing, [0, 0, 0])


class TestShapesAndDtypes:
    light = [PointLight((0, 1, 2))]

    @pytest.mark.parametrize("shape", [(3,), (7, 3), (4, 5, 3), (2, 3, 4, 3)])
    def test_leading_shapes(self, shape):
        rng = np.random.default_rng(5)
        points = rng.normal(size=shape)
        normals = rng.normal(size=shape)
        result = shade(points, normals, self.light, Material())
        assert result.shape == shape
        flat = shade(points.reshape(-1, 3), normals.reshape(-1, 3), self.light, Material())
        np.testing.assert_array_equal(result.reshape(-1, 3), flat)

    @pytest.mark.parametrize("dtype", [np.float32, np.float64])
    def test_dtype_preserved(self, dtype):
        result = shade(np.zeros((5, 3), dtype), np.ones((5, 3), dtype), self.light, Material())
        assert result.dtype == dtype

    def test_integer_dtype_rejected(self):
        with pytest.raises(TypeError, match="points: dtype"):
            shade(np.zeros((5, 3), np.int32), np.ones((5, 3)), self.light, Material())

    def test_wrong_last_axis(self):
        with pytest.raises(ValueError, match=r"points: shape must be \(\.\.\., 3\)"):
            shade(np.zeros((5, 4)), np.ones((5, 4)), self.light, Material())

    def test_mismatched_shapes(self):
        with pytest.raises(ValueError, match="normals: shape"):
            shade(np.zeros((5, 3)), np.ones((4, 3)), self.light, Material())

    def test_empty(self):
        assert shade(np.zeros((0, 3)), np.zeros((0, 3)), self.light, Material()).shape == (0, 3)


class TestBadInput:
    light = [PointLight((0, 1, 2))]

    @pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
    def test_non_finite_points(self, bad):
        points = np.zeros((300, 3))
        points[257, 1] = bad
        with pytest.raises(ValueError, match=r"points: 1 samples are NaN or infinite, first at \(257,\)"):
            shade(points, np.ones((300, 3)), self.light, Material())

    def test_non_finite_normals(self):
        normals = np.ones((10, 3))
        normals[3, 0] = np.nan
        with pytest.raises(ValueError, match="normals: 1 samples are NaN"):
            shade(np.zeros((10, 3)), normals, self.light, Material())

    def test_zero_normal(self):
        normals = np.ones((10, 3))
        normals[4] = 0.0
        with pytest.raises(ValueError, match=r"normals: 1 normals have zero length, first at \(4,\)"):
            shade(np.zeros((10, 3)), normals, self.light, Material())

    def test_zero_attenuation_at_a_sample(self):
        light = PointLight((0, 0, 0), attenuation=(0, 1, 0))
        with pytest.raises(ValueError, match="attenuation .* is zero at 1 sample"):
            shade(np.zeros((1, 3)), np.ones((1, 3)), [light], Material())

    def test_never_nan_in_output(self):
        # samples at a light's position with k_c > 0, at the eye, and with the light exactly opposite v
        points = np.array([[0.0, 0, 1], [0, 0, 0], [0, 0, 0.5]])
        normals = np.array([[0.0, 0, 1], [0, 0, 1], [0, 0, 1]])
        lights = [PointLight((0, 0, 1)), SpotLight((0, 0, 1), (0, 0, -1), cutoff=20)]
        for model in (LightModel.slides(), LightModel.opengl(local_viewer=True)):
            assert np.isfinite(shade(points, normals, lights, Material(specular=(1, 1, 1)), model)).all()

    def test_material_ids_out_of_range(self):
        with pytest.raises(ValueError, match=r"material_ids: must be in \[0, 1\], got 2"):
            shade(np.zeros((2, 3)), np.ones((2, 3)), self.light, [Material(), Material()],
                  material_ids=np.array([0, 2]))

    def test_gl_limits_in_opengl_preset(self):
        shiny = Material(shininess=129)
        shade(np.zeros((1, 3)), np.ones((1, 3)), self.light, shiny, LightModel.slides())
        with pytest.raises(ValueError, match=r"materials\[0\]\.shininess: must be in \[0, 128\]"):
            shade(np.zeros((1, 3)), np.ones((1, 3)), self.light, shiny, LightModel.opengl())
        with pytest.raises(ValueError, match=r"materials\[1\]\.shininess: must be in \[0, 128\]"):
            shade(np.zeros((1, 3)), np.ones((1, 3)), self.light, Material(), LightModel.opengl(two_sided=True),
                  back_material=shiny)
        spot = SpotLight((0, 0, 1), exponent=200)
        with pytest.raises(ValueError, match=r"lights\[0\].exponent"):
            shade(np.zeros((1, 3)), np.ones((1, 3)), [spot], Material(), LightModel.opengl())

    def test_not_a_light(self):
        with pytest.raises(TypeError, match=r"lights\[1\]"):
            shade(np.zeros((1, 3)), np.ones((1, 3)), [PointLight((0, 0, 1)), "sun"], Material())



@pytest.mark.parametrize("model", [LightModel.slides(), LightModel.slides(two_sided=True)])
def test_front_facing_has_an_entry_per_sample(model):
    # the kernel reads front_facing[i] for every sample, two-sided or not
    from phonglab.shading.shade import _front_facing

    points = np.zeros((1000, 3))
    normals = np.tile([0.0, 0.0, 1.0], (1000, 1))
    facing = _front_facing(None, points, normals, np.array([0.0, 0, 5]), np.array([0.0, 0, 1]), model, (1000,))
    assert facing.shape == (1000,) and facing.all()


def test_uniform_material_rows_and_flags_are_made_once_per_size():
    # one material, one side: the kernel reads arrays of one value, shared by the calls with as many samples
    from phonglab.shading.shade import _front_facing, _material_rows

    ids = _material_rows(None, 1, (40, 25))
    assert ids.shape == (1000,) and ids.dtype == np.int32 and not ids.any()
    assert _material_rows(None, 1, (1000,)) is ids and _material_rows(None, 1, (999,)) is not ids
    points, normals = np.zeros((1000, 3)), np.tile([0.0, 0.0, 1.0], (1000, 1))
    facing = _front_facing(None, points, normals, np.zeros(3), np.array([0.0, 0, 1]), LightModel.slides(), (1000,))
    assert facing.dtype == np.bool_ and facing.all()
    assert _front_facing(None, points, normals, np.zeros(3), np.array([0.0, 0, 1]), LightModel.slides(),
                         (1000,)) is facing
    first, _ = shade(points, normals, [PointLight((0, 0, 1))], Material(), aovs=True)
    again, _ = shade(points, normals, [PointLight((0, 0, 1))], Material(), aovs=True)
    np.testing.assert_array_equal(first, again)
    assert not ids.any() and facing.all()  # the shading left them as they were


class TestValidatedBeforeTheKernel:
    """Every argument is checked before the kernel runs; finite accepted input gives finite output."""

    points32 = np.zeros((4, 3), dtype=np.float32)
    normals32 = np.tile(np.float32([0, 0, 1]), (4, 1))

    def test_tiny_normals_are_refused_by_name(self):
        with pytest.raises(ValueError, match=r"normals: 4 normals are too short or too long .* first at \(0,\)"):
            shade(np.zeros((4, 3)), np.tile([0, 0, 1e-200], (4, 1)), [PointLight((0, 0, 1))], Material())

    def test_points_whose_squared_distance_overflows(self):
        with pytest.raises(ValueError, match=r"points: 4 samples lie beyond ±5.33e\+18"):
            shade(self.points32 + np.float32(1e20), self.normals32, [PointLight((0, 0, 1))], Material())

    def test_light_position_beyond_float32_distances(self):
        with pytest.raises(ValueError, match=r"lights\[1\]\.position: must be within"):
            shade(self.points32, self.normals32, [AmbientLight((1, 1, 1)), PointLight((1e30, 0, 0))], Material())

    def test_product_overflowing_float32_names_both_factors(self):
        light = PointLight((0, 0, 1), diffuse=(1e30,) * 3)
        with pytest.raises(ValueError, match=r"lights\[0\]\.diffuse: times material\.diffuse overflows float32"):
            shade(self.points32, self.normals32, [light], Material(diffuse=(1e20,) * 3))

    def test_attenuation_overflow_names_the_light(self):
        # 1/(k_c) = 1/1e-44 is beyond float32 at the light's own position
        lights = [DirectionalLight((0, 0, -1)), PointLight((0, 0, 0), attenuation=(1e-44, 0, 0))]
        with pytest.raises(ValueError, match=r"lights\[1\]: its contribution overflows float32 at sample \(0,\)"):
            shade(self.points32, self.normals32, lights, Material())

    def test_sum_of_lights_overflowing(self):
        lights = [DirectionalLight((0, 0, -1), diffuse=(3e38,) * 3)] * 3
        with pytest.raises(ValueError, match="lights: the sum of the lights' contributions overflows float32"):
            shade(self.points32, self.normals32, lights, Material(diffuse=(1, 1, 1)))
        # clamped like OpenGL, the overflow is 1, as GL's own clamp gives
        clamped = shade(self.points32, self.normals32, lights, Material(diffuse=(1, 1, 1)), LightModel.opengl())
        np.testing.assert_array_equal(clamped, 1.0)

    def test_weights_must_be_shading_weights(self):
        with pytest.raises(TypeError, match="weights: expected a ShadingWeights, got dict"):
            shade(self.points32, self.normals32, [PointLight((0, 0, 1))], Material(), weights={})

    def test_weights_for_fewer_lights_are_refused(self):
        from phonglab.shading import rgb_weights

        lights = [PointLight((0, 0, 1)), DirectionalLight((0, 0, -1))]
        short = rgb_weights([Material()] * 2, lights[:1], [], LightModel.slides())
        with pytest.raises(ValueError, match=r"weights\.ambient: shape must be \(2, 2, 3\)"):
            shade(self.points32, self.normals32, lights, Material(), weights=short)

    def test_weights_entry_beyond_float32(self):
        from phonglab.shading import ShadingWeights, rgb_weights

        w = rgb_weights([Material()] * 2, [PointLight((0, 0, 1))], [], LightModel.slides())
        big = ShadingWeights(w.ambient, w.diffuse, w.specular, w.emission + [0, 0, 1e39], w.global_ambient,
                             w.shininess)
        with pytest.raises(ValueError, match=r"weights\.emission\[0, 2\]: must be finite and within float32"):
            shade(self.points32, self.normals32, [PointLight((0, 0, 1))], Material(), weights=big)

    @pytest.mark.parametrize(("kwargs", "error", "key"), [
        (dict(lights=None), TypeError, "lights"),
        (dict(material=None), TypeError, "material"),
        (dict(material=[Material()] * 2, material_ids=[[0], [0, 1], [], [1]]), ValueError, "material_ids"),
        (dict(aovs="yes"), ValueError, "aovs"),
        (dict(eye=(1e30, 0, 0)), ValueError, "eye"),
    ])
    def test_bad_argument_named(self, kwargs, error, key):
        arguments = dict(points=self.points32, normals=self.normals32, lights=[PointLight((0, 0, 1))],
                         material=Material()) | kwargs
        with pytest.raises(error, match=rf"^{key}: "):
            shade(**arguments)
