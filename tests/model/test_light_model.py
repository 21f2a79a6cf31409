"""LightModel: presets, flags, and OpenGL's parameter limits."""

import pytest

from phonglab import LightModel, Material, PointLight, SpotLight
from phonglab.errors import InputError
from phonglab.model import GL_SHININESS_MAX, GL_SPOT_EXPONENT_MAX


class TestPresets:
    def test_slides(self):
        model = LightModel.slides()
        assert (model.specular, model.local_viewer, model.two_sided, model.clamp) == ("phong", True, False, "none")
        assert model.global_ambient == (0.0, 0.0, 0.0)
        assert not model.gl_limits

    def test_opengl(self):
        model = LightModel.opengl()
        assert model.global_ambient == (0.2, 0.2, 0.2)
        assert (model.specular, model.local_viewer, model.two_sided, model.separate_specular) == \
            ("blinn", False, False, False)
        assert (model.clamp, model.gl_limits) == ("final", True)

    def test_flags_change_on_either_preset(self):
        assert LightModel.slides(clamp="final").clamp == "final"
        assert LightModel.opengl(clamp="none").clamp == "none"
        assert LightModel.opengl().replace(local_viewer=True).local_viewer

    def test_choice_is_stored_canonical(self):
        assert LightModel.slides(specular="Blinn").specular == "blinn"

    @pytest.mark.parametrize(
        ("changes", "key", "message"),
        [
            ({"specular": "cook-torrance"}, "specular", r"^specular: must be one of 'phong', 'blinn'"),
            ({"clamp": "always"}, "clamp", r"^clamp: must be one of 'none', 'final'"),
            ({"two_sided": 1}, "two_sided", r"^two_sided: expected true or false, got 1$"),
            ({"global_ambient": (0, float("nan"), 0)}, "global_ambient", r"^global_ambient: must be finite"),
        ],
    )
    def test_bad_flags_name_the_parameter(self, changes, key, message):
        with pytest.raises(InputError, match=message) as caught:
            LightModel.slides(**changes)
        assert caught.value.key == key and caught.value.value == changes[key]

    def test_flags_dict(self):
        assert LightModel.opengl().flags["specular"] == "blinn"


class TestGlLimits:
    def test_limits_are_opengls(self):
        assert (GL_SHININESS_MAX, GL_SPOT_EXPONENT_MAX) == (128.0, 128.0)

    def test_only_under_gl_limits(self):
        shiny, spot = Material(shininess=200), SpotLight((0, 0, 0), exponent=200)
        LightModel.slides().check_material(shiny)
        LightModel.slides().check_light(spot)
        LightModel.opengl(gl_limits=False).check_limits([shiny], [spot])

    def test_limit_itself_is_allowed(self):
        model = LightModel.opengl()
        model.check_material(Material(shininess=128))
        model.check_light(SpotLight((0, 0, 0), exponent=128))

    def test_shininess(self):
        with pytest.raises(InputError) as caught:
            LightModel.opengl().check_material(Material(shininess=128.5))
        error = caught.value
        assert (error.key, error.value, error.reason) == \
            ("shininess", 128.5, "must be in [0, 128] for OpenGL (GL_INVALID_VALUE)")

    def test_spot_exponent(self):
        with pytest.raises(InputError) as caught:
            LightModel.opengl().check_light(SpotLight((0, 0, 0), exponent=129))
        assert (caught.value.key, caught.value.value) == ("exponent", 129.0)

    def test_check_limits_names_the_index(self):
        model = LightModel.opengl()
        lights = [PointLight((0, 0, 1)), SpotLight((0, 0, 0), exponent=300)]
        with pytest.raises(InputError) as caught:
            model.check_limits([Material(), Material(shininess=5)], lights)
        assert (caught.value.key, caught.value.value) == ("lights[1].exponent", 300.0)
        with pytest.raises(InputError) as caught:
            model.check_limits([Material(), Material(shininess=500)], lights)
        assert caught.value.key == "materials[1].shininess"
