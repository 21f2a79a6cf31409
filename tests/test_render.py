"""render(): pixel values of simple scenes against the formulas worked by hand, supersampling, coverage
(premultiplied RGB over the background) and AOVs."""

import math

import numpy as np
import pytest

from phonglab.render import render
from phonglab.scene.load import scene_from_dict


def ortho_scene(objects, lights, materials, width=64, height=64, samples=1, view_height=4.0, **render_keys):
    return scene_from_dict({
        "render": {"width": width, "height": height, "samples": samples, **render_keys},
        "camera": {"type": "orthographic", "position": [0, 0, 10], "look_at": [0, 0, 0], "height": view_height},
        "materials": materials,
        "lights": lights,
        "objects": objects,
    })


def pixel_centres(width, height, view_height):
    """World (x, y) of each pixel centre for the orthographic camera above (row 0 at the top)."""
    pixel = view_height / height
    x = (np.arange(width) + 0.5 - width / 2) * pixel
    y = (height / 2 - np.arange(height) - 0.5) * pixel
    return np.meshgrid(x, y)


class TestHandComputedPixels:
    def test_sphere_lit_head_on(self):
        # Unit sphere at the origin, directional light travelling along −z, viewer along +z (orthographic,
        # local viewer at z = 10). Diffuse only: colour = R_d · (n·d) = R_d · n_z with n = (x, y, √(1−x²−y²)).
        scene = ortho_scene(
            objects=[{"type": "sphere", "material": "m"}],
            lights=[{"type": "directional", "direction": [0, 0, -1]}],
            materials={"m": {"ambient": [0, 0, 0], "diffuse": [0.8, 0.5, 0.2]}},
            background=[0.1, 0.2, 0.3],
        )
        result = render(scene)
        x, y = pixel_centres(64, 64, 4.0)
        r2 = x**2 + y**2
        inside = r2 < 0.98
        expected = np.sqrt(np.clip(1 - r2, 0, None))[..., None] * np.array([0.8, 0.5, 0.2])
        np.testing.assert_allclose(result.rgb[inside], expected[inside], rtol=2e-5, atol=2e-6)
        outside = r2 > 1.02
        assert (result.rgb[outside] == 0).all() and (result.alpha[outside] == 0).all()  # premultiplied: nothing
        assert (result.alpha[inside] == 1).all()
        shown = result.over_background()
        np.testing.assert_allclose(shown[outside], np.broadcast_to([0.1, 0.2, 0.3], (outside.sum(), 3)), rtol=1e-7)
        np.testing.assert_allclose(shown[inside], expected[inside], rtol=2e-5, atol=2e-6)

    def test_plane_under_spot_across_the_cone_edge(self):
        # Plane z = 0 facing the camera; spot at (0, 0, 2) pointing down −z, δ = 30°, τ = 4, k_q = 0.25.
        # At radius ρ: d = 2/√(4 + ρ²)·(…), cos = 2/√(4 + ρ²), att = 1/(1 + 0.25(4 + ρ²)),
        # colour = R_d · att · cos^τ · (n·d) with n·d = cos, and 0 beyond ρ = 2 tan 30°.
        scene = ortho_scene(
            objects=[{"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "m"}],
            lights=[{"type": "spot", "position": [0, 0, 2], "direction": [0, 0, -1], "cutoff": 30.0,
                     "exponent": 4.0, "attenuation": [1.0, 0.0, 0.25]}],
            materials={"m": {"ambient": [0, 0, 0], "diffuse": [1, 1, 1]}},
        )
        result = render(scene).rgb[..., 0]
        x, y = pixel_centres(64, 64, 4.0)
        rho2 = x**2 + y**2
        cos = 2 / np.sqrt(4 + rho2)
        expected = np.where(cos >= math.cos(math.radians(30)), cos**4 * cos / (1 + 0.25 * (4 + rho2)), 0.0)
        edge = np.abs(np.sqrt(rho2) - 2 * math.tan(math.radians(30))) < 0.02
        np.testing.assert_allclose(result[~edge], expected[~edge], rtol=2e-5, atol=1e-6)
        assert (result[expected == 0] == 0).all() and (result[expected > 0] > 0).all()

    def test_perspective_specular_highlight_at_mirror_point(self):
        # Camera and point light at the same place on the axis: the highlight (r·v = 1) is at the sphere's
        # nearest point, imaged at the picture centre; there colour = R_d + R_s with no attenuation.
        scene = scene_from_dict({
            "render": {"width": 33, "height": 33, "samples": 1},
            "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 30},
            "materials": {"m": {"ambient": [0, 0, 0], "diffuse": [0.3, 0.3, 0.3], "specular": [0.5, 0.5, 0.5],
                                "shininess": 20}},
            "lights": [{"type": "point", "position": [0, 0, 5]}],
            "objects": [{"type": "sphere", "material": "m"}],
        })
        rgb = render(scene).rgb
        np.testing.assert_allclose(rgb[16, 16], [0.8, 0.8, 0.8], rtol=1e-5)
        assert rgb[16, 16, 0] == rgb[..., 0].max()


def emissive_disc(clamp="none", background=(0.0, 0.0, 0.0)):
    """An emissive disc (emission (4, 2, 0.5), radius 1.3) whose edge crosses pixels: 16×16, 4×4 samples per pixel."""
    return ortho_scene(
        objects=[{"type": "sphere", "radius": 1.3, "material": "glow"}],
        lights=[],
        materials={"glow": {"ambient": [0, 0, 0], "diffuse": [0, 0, 0], "emission": [4.0, 2.0, 0.5]}},
        width=16, height=16, samples=4, clamp=clamp, background=list(background),
    )


class TestSupersampling:
    def scene(self, clamp):
        return emissive_disc(clamp)

    def test_hdr_averages_unclamped_samples(self):
        result = render(self.scene("none"), keep_samples=True)
        np.testing.assert_allclose(result.rgb, result.samples.mean(axis=2), rtol=1e-6)
        assert result.rgb.max() == pytest.approx(4.0)
        coverage = (result.samples[..., 0] > 0).mean(axis=2)
        np.testing.assert_allclose(result.rgb[..., 0], 4.0 * coverage, rtol=1e-6)

    def test_clamped_model_clamps_each_sample_before_averaging(self):
        result = render(self.scene("final"), keep_samples=True)
        np.testing.assert_allclose(result.rgb, np.clip(result.samples, 0, 1).mean(axis=2), rtol=1e-6)
        # clamp-then-average differs from average-then-clamp at the antialiased edge
        edge = (result.samples[..., 0] > 0).mean(axis=2)
        partial = (edge > 0) & (edge < 1)
        assert partial.any()
        average_then_clamp = np.clip(result.samples.mean(axis=2), 0, 1)
        assert (np.abs(result.rgb - average_then_clamp)[partial].max()) > 0.1


class TestAovs:
    def test_terms_sum_to_the_unclamped_picture(self):
        scene = ortho_scene(
            objects=[{"type": "sphere", "material": "m"},
                     {"type": "plane", "point": [0, 0, -1], "normal": [0, 0, 1], "material": "m"}],
            lights=[{"type": "point", "position": [1, 1, 3], "ambient": [0.2, 0.2, 0.2]},
                    {"type": "ambient", "colour": [0.1, 0.1, 0.1]}],
            materials={"m": {"specular": [1, 1, 1], "shininess": 30, "emission": [0.05, 0, 0]}},
            samples=2,
        )
        result = render(scene, aovs=True)
        layers = result.aovs
        total = layers["emission"] + layers["ambient"] + layers["diffuse"] + layers["specular"]
        np.testing.assert_allclose(total, result.rgb, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(np.linalg.norm(layers["N"], axis=-1), 1.0, rtol=1e-5)
        centre = layers["Z"][32, 32]
        assert centre == pytest.approx(9.0, abs=0.01)  # the sphere's top at z = 1 seen from z = 10
        assert layers["clipped"].max() == 1.0 and layers["clipped"].min() == 0.0
        assert ((result.rgb > 1).any(axis=-1) <= (layers["clipped"] > 0)).all()


class TestCoverage:
    """``alpha``: the fraction of samples that hit; ``rgb`` premultiplied; the background composited for display."""

    def test_alpha_counts_the_samples_inside_the_disc(self):
        result = render(emissive_disc())
        # The 4×4 sample grid of each pixel (cell centres), in world units of the 4-unit-high orthographic view.
        offsets = (np.arange(4) + 0.5) / 4
        rows, columns = np.arange(16), np.arange(16)
        x = ((columns[None, :, None, None] + offsets[None, None, None, :]) - 8) * 0.25
        y = (8 - (rows[:, None, None, None] + offsets[None, None, :, None])) * 0.25
        inside = (x**2 + y**2 < 1.3**2).reshape(16, 16, 16)
        np.testing.assert_array_equal(result.alpha, inside.mean(axis=2))
        partial = (result.alpha > 0) & (result.alpha < 1)
        assert partial.sum() > 20  # the edge crosses pixels

    def test_premultiplied_rgb_over_the_background_is_the_average_of_the_samples(self):
        background = (0.3, 0.6, 0.9)
        result = render(emissive_disc(background=background), keep_samples=True)
        np.testing.assert_allclose(result.rgb, result.alpha[..., None] * [4.0, 2.0, 0.5], rtol=1e-6)
        # keep_samples fills background samples with the background colour, as the PNG shows them
        np.testing.assert_allclose(result.over_background(), result.samples.mean(axis=2), rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(result.background, np.float32(background))

    def test_a_clamping_model_composites_over_the_clamped_background(self):
        result = render(emissive_disc("final", background=(1.5, 0.3, 2.0)), keep_samples=True)
        np.testing.assert_array_equal(result.background, np.float32([1.0, 0.3, 1.0]))
        np.testing.assert_allclose(result.over_background(), np.clip(result.samples, 0, 1).mean(axis=2),
                                   rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(result.rgb, result.alpha[..., None] * [1.0, 1.0, 0.5], rtol=1e-6)

    def test_aovs_are_premultiplied_and_clipped_counts_hit_samples_only(self):
        result = render(emissive_disc(background=(2.0, 2.0, 2.0)), aovs=True)
        np.testing.assert_allclose(result.aovs["emission"], result.rgb, rtol=1e-6)
        assert (result.aovs["diffuse"] == 0).all()
        # every hit sample clips (emission 4 > 1); the over-bright background is the display's, not the render's
        np.testing.assert_array_equal(result.aovs["clipped"], result.alpha)


class TestMemoryEstimate:
    """A picture that cannot fit is refused before anything is allocated, naming the keys and the estimate."""

    SCENE = {"camera": {"position": [0, 0, 5]}, "materials": {"m": {}},
             "objects": [{"type": "sphere", "material": "m"}]}

    def test_estimate_grows_with_every_buffer(self):
        from phonglab.render import memory_needed

        base = memory_needed(100, 50, 2)
        assert memory_needed(200, 50, 2) > base and memory_needed(100, 50, 3) > base
        assert memory_needed(100, 50, 2, aovs=True) > base and memory_needed(100, 50, 2, keep_samples=True) > base
        # rays alone: origins and directions, 2 × 3 float64 per sample
        assert base >= 100 * 50 * 4 * 48

    def test_huge_picture_is_a_scene_error_with_the_keys(self):
        from phonglab.errors import SceneError

        scene = scene_from_dict({**self.SCENE, "render": {"width": 100000, "height": 100000}})
        with pytest.raises(SceneError) as caught:
            render(scene)
        error = caught.value
        assert error.key == "render" and error.value == {"width": 100000, "height": 100000, "samples": 2}
        assert "render.width, render.height or render.samples" in error.reason and "GiB" in error.reason


class TestTraceOnceShadeMany:
    """trace_scene + shade_scene: one trace shaded with other materials, lights and models is each one's render."""

    @staticmethod
    def variant(**changes):
        import tomllib

        from phonglab.scene import DEFAULT_SCENE

        doc = tomllib.loads(DEFAULT_SCENE.read_text(encoding="utf-8"))
        doc["render"].update({"width": 48, "height": 30, **changes.pop("render", {})})
        for key, value in changes.items():
            doc[key] = value(doc[key])
        return scene_from_dict(doc, folder=DEFAULT_SCENE.parent)

    def test_shading_one_trace_gives_each_scene_its_own_render(self):
        from phonglab.render import shade_scene, trace_scene

        base = self.variant()
        traced = trace_scene(base, aovs=True)
        variants = [
            base,
            self.variant(materials=lambda m: {**m, "teapot": {**m["teapot"], "shininess": 4.0}}),
            self.variant(lights=lambda lights: lights[1:], render={"model": "opengl", "background": [0.5, 0, 0]}),
            self.variant(objects=lambda objects: [{**o, "material": "gold"} for o in objects]),
        ]
        pictures = set()
        for scene in variants:
            shaded, alone = shade_scene(scene, traced, aovs=True), render(scene, aovs=True)
            assert shaded.rgb.tobytes() == alone.rgb.tobytes() and shaded.alpha.tobytes() == alone.alpha.tobytes()
            assert list(shaded.aovs) == list(alone.aovs)
            assert all(shaded.aovs[k].tobytes() == alone.aovs[k].tobytes() for k in alone.aovs)
            assert (shaded.background == alone.background).all()
            pictures.add(shaded.rgb.tobytes())
        assert len(pictures) == len(variants)  # each variant shades differently

    def test_render_band_by_band_is_trace_then_shade_with_its_progress_in_order(self):
        from phonglab.render import shade_scene, trace_scene

        scene = self.variant(render={"height": 70})  # three bands of rows, the last one short
        reported = []
        alone = render(scene, aovs=True, keep_samples=True, progress=lambda done, total: reported.append((done, total)))
        shaded = shade_scene(scene, trace_scene(scene, aovs=True), aovs=True, keep_samples=True)
        assert shaded.rgb.tobytes() == alone.rgb.tobytes() and shaded.alpha.tobytes() == alone.alpha.tobytes()
        assert shaded.samples.tobytes() == alone.samples.tobytes()
        assert all(shaded.aovs[k].tobytes() == alone.aovs[k].tobytes() for k in alone.aovs)
        assert reported == [(32, 70), (64, 70), (70, 70)]

    def test_a_trace_of_another_size_or_without_geometry_layers_is_refused(self):
        from phonglab.render import shade_scene, trace_scene

        traced = trace_scene(self.variant())
        with pytest.raises(ValueError, match="not this scene's"):
            shade_scene(self.variant(render={"samples": 1}), traced)
        with pytest.raises(ValueError, match="not this scene's"):
            shade_scene(self.variant(objects=lambda objects: objects[:-1]), traced)
        with pytest.raises(ValueError, match="aovs=True"):
            shade_scene(self.variant(), traced, aovs=True)
