"""Light value objects and light_from_gl(): validation and GL semantics."""

import math

import numpy as np
import pytest

from phonglab import AmbientLight, DirectionalLight, PointLight, SpotLight, light_from_gl
from phonglab.errors import InputError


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
        with pytest.raises(InputError) as caught:
            light.replace(cutoff=120)
        assert (caught.value.key, caught.value.value) == ("cutoff", 120)

    @pytest.mark.parametrize(
        ("build", "key", "reason"),
        [
            (lambda: PointLight((0, np.nan, 0)), "position", "must be finite"),
            (lambda: DirectionalLight((0, 0, 0)), "direction", "must be a non-zero direction"),
            (lambda: PointLight((0, 0, 0), attenuation=(1, -1, 0)), "attenuation", "k_l must be >= 0"),
            (lambda: PointLight((0, 0, 0), attenuation=(0, 0, 0)), "attenuation",
             "k_c + k_l d + k_q d^2 is zero everywhere"),
            (lambda: SpotLight((0, 0, 0), cutoff=120), "cutoff", "must be in [0, 90] or 180"),
            (lambda: SpotLight((0, 0, 0), cutoff=-1), "cutoff", "must be in [0, 90] or 180"),
            (lambda: SpotLight((0, 0, 0), exponent=-2), "exponent", "must be >= 0"),
            (lambda: SpotLight((0, 0, 0), exponent=math.inf), "exponent", "must be finite"),
            (lambda: AmbientLight((1, 1, math.inf)), "colour", "must be finite"),
        ],
    )
    def test_bad_values_name_the_parameter(self, build, key, reason):
        with pytest.raises(InputError) as caught:
            build()
        assert (caught.value.key, caught.value.reason, caught.value.source) == (key, reason, None)
        assert str(caught.value).startswith(f"{key}: {reason}, got ")

    def test_error_carries_the_value(self):
        with pytest.raises(InputError) as caught:
            SpotLight((0, 0, 0), cutoff=120)
        assert caught.value.value == 120
        assert str(caught.value) == "cutoff: must be in [0, 90] or 180, got 120"

    @pytest.mark.parametrize("value", ["red", 1.0, (1, 2), [[1, 2, 3]]])
    def test_bad_triples(self, value):
        with pytest.raises(InputError, match="^diffuse: expected an array of 3 numbers") as caught:
            PointLight((0, 0, 0), diffuse=value)
        assert caught.value.value is value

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
        ("kwargs", "key", "reason"),
        [
            ({"spot_exponent": 129}, "spot_exponent", "must be in [0, 128] for OpenGL (GL_INVALID_VALUE)"),
            ({"spot_exponent": -1}, "spot_exponent", "must be in [0, 128] for OpenGL (GL_INVALID_VALUE)"),
            ({"spot_cutoff": 91}, "spot_cutoff", "must be in [0, 90] or 180"),
            ({"linear_attenuation": -0.1}, "linear_attenuation", "must be >= 0"),
            ({"position": (0, 0, 0, 0)}, "position", "must be a non-zero direction"),
            ({"position": (0, 0, np.nan, 1)}, "position", "must be finite"),
            ({"position": (0, 0, 1)}, "position", "expected (x, y, z, w)"),
            ({"position": 3}, "position", "expected (x, y, z, w)"),
            ({"index": -1}, "index", "must be >= 0"),
            ({"index": 1.0}, "index", "expected an integer"),
            ({"position": (0, 0, 1, 0), "diffuse": (1, 1)}, "diffuse", "expected an array of 3 numbers"),
        ],
    )
    def test_gl_invalid_values(self, kwargs, key, reason):
        with pytest.raises(InputError) as caught:
            light_from_gl(**kwargs)
        assert (caught.value.key, caught.value.reason) == (key, reason)
