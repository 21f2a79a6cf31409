"""Light value objects and light_from_gl(): validation and GL semantics."""

import math

import numpy as np
import pytest

from phonglab import AmbientLight, DirectionalLight, PointLight, SpotLight, light_from_gl


class TestValueObjects:
    def test_directions_are_normalised(self):
        assert DirectionalLight((0, 0, -5)).direction == (0.0, 0.0, -1.0)
        assert SpotLight((0, 0, 0), (3, 0, 4)).direction == pytest.approx((0.6, 0.0, 0.8))

    def test_immutable(self):
        light = PointLight((1, 2, 3))
        with pytest.raises(AttributeError):
            light.position = (0, 0, 0)

    def test_replace_validates(self):
        light = SpotLight((0, 0, 0))
        assert light.replace(cutoff=10).cutoff == 10
        with pytest.raises(ValueError, match="SpotLight.cutoff"):
            light.replace(cutoff=120)

    @pytest.mark.parametrize(
        ("build", "message"),
        [
            (lambda: PointLight((0, np.nan, 0)), r"PointLight.position: must be finite"),
            (lambda: DirectionalLight((0, 0, 0)), r"DirectionalLight.direction: must be a non-zero direction"),
            (lambda: PointLight((0, 0, 0), attenuation=(1, -1, 0)), r"PointLight.attenuation: k_l must be >= 0"),
            (lambda: PointLight((0, 0, 0), attenuation=(0, 0, 0)), r"zero everywhere"),
            (lambda: SpotLight((0, 0, 0), cutoff=120), r"SpotLight.cutoff: must be in \[0, 90\] or 180, got 120"),
            (lambda: SpotLight((0, 0, 0), cutoff=-1), r"SpotLight.cutoff"),
            (lambda: SpotLight((0, 0, 0), exponent=-2), r"SpotLight.exponent: must be >= 0"),
            (lambda: SpotLight((0, 0, 0), exponent=math.inf), r"SpotLight.exponent: must be finite"),
            (lambda: AmbientLight((1, 1, math.inf)), r"AmbientLight.colour: must be finite"),
        ],
    )
    def test_bad_values(self, build, message):
        with pytest.raises(ValueError, match=message):
            build()

    @pytest.mark.parametrize("value", ["red", 1.0, (1, 2), [[1, 2, 3]]])
    def test_bad_triples(self, value):
        with pytest.raises(TypeError, match="PointLight.diffuse: expected three numbers"):
            PointLight((0, 0, 0), diffuse=value)

    def test_cos_cutoff(self):
        assert SpotLight((0, 0, 0), cutoff=60).cos_cutoff == pytest.approx(0.5)
        assert SpotLight((0, 0, 0), cutoff=180).cos_cutoff == -1.0


class TestLightFromGl:
    def test_gl_defaults_light0_white_others_black(self):
        light0 = light_from_gl()
        assert isinstance(light0, DirectionalLight)
        assert light0.direction == (0.0, 0.0, -1.0)  # GL's (0, 0, 1, 0) points towards the light
        assert light0.diffuse == light0.specular == (1.0, 1.0, 1.0)
        assert light0.ambient == (0.0, 0.0, 0.0)
        light3 = light_from_gl(index=3)
        assert light3.diffuse == light3.specular == (0.0, 0.0, 0.0)

    def test_w0_points_towards_light(self):
        light = light_from_gl(position=(1, 1, 0, 0))
        assert light.direction == pytest.approx((-math.sqrt(0.5), -math.sqrt(0.5), 0.0))

    def test_homogeneous_position_divides_by_w(self):
        light = light_from_gl(position=(2, 4, 6, 2), linear_attenuation=0.5)
        assert isinstance(light, PointLight)
        assert light.position == (1.0, 2.0, 3.0)
        assert light.attenuation == (1.0, 0.5, 0.0)

    def test_cutoff_gives_spot(self):
        light = light_from_gl(position=(0, 0, 0, 1), spot_cutoff=30, spot_exponent=4, spot_direction=(0, -2, 0))
        assert isinstance(light, SpotLight)
        assert (light.cutoff, light.exponent, light.direction) == (30.0, 4.0, (0.0, -1.0, 0.0))

    def test_directional_spot_factor_is_folded_in(self):
        # GL 2.1: P_pli V for a w = 0 light is −(x, y, z): constant spot factor (−d·s)^τ
        inside = light_from_gl(position=(0, 0, 1, 0), spot_direction=(0, 0.6, -0.8), spot_cutoff=45,
                               spot_exponent=2)
        assert inside.diffuse == pytest.approx((0.64, 0.64, 0.64))
        outside = light_from_gl(position=(0, 0, 1, 0), spot_direction=(0, 1, 0), spot_cutoff=45)
        assert outside.diffuse == (0.0, 0.0, 0.0)

    @pytest.mark.parametrize(
        ("kwargs", "message"),
        [
            ({"spot_exponent": 129}, r"spot_exponent: must be in \[0, 128\]"),
            ({"spot_exponent": -1}, r"spot_exponent"),
            ({"spot_cutoff": 91}, r"spot_cutoff: must be in \[0, 90\] or 180, got 91"),
            ({"linear_attenuation": -0.1}, r"linear_attenuation: must be >= 0"),
            ({"position": (0, 0, 0, 0)}, r"position: must be a non-zero direction"),
            ({"position": (0, 0, np.nan, 1)}, r"position: must be finite"),
            ({"index": -1}, r"index"),
        ],
    )
    def test_gl_invalid_values(self, kwargs, message):
        with pytest.raises(ValueError, match=message):
            light_from_gl(**kwargs)

    def test_position_must_be_homogeneous(self):
        with pytest.raises(TypeError, match=r"position: expected \(x, y, z, w\)"):
            light_from_gl(position=(0, 0, 1))
