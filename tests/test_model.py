"""LightModel presets and flags; Material defaults."""

import pytest

from phonglab import LightModel, Material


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

    @pytest.mark.parametrize(
        ("changes", "error", "message"),
        [
            ({"specular": "cook-torrance"}, ValueError, r"LightModel.specular: must be one of 'phong', 'blinn'"),
            ({"clamp": "always"}, ValueError, r"LightModel.clamp"),
            ({"two_sided": 1}, TypeError, r"LightModel.two_sided: expected true or false"),
            ({"global_ambient": (0, float("nan"), 0)}, ValueError, r"LightModel.global_ambient: must be finite"),
        ],
    )
    def test_bad_flags(self, changes, error, message):
        with pytest.raises(error, match=message):
            LightModel.slides(**changes)

    def test_flags_dict(self):
        assert LightModel.opengl().flags["specular"] == "blinn"


class TestMaterial:
    def test_gl_defaults(self):
        material = Material()
        assert material.ambient == (0.2, 0.2, 0.2)
        assert material.diffuse == (0.8, 0.8, 0.8)
        assert material.specular == material.emission == (0.0, 0.0, 0.0)
        assert material.shininess == 0.0

    def test_bad_values(self):
        with pytest.raises(ValueError, match="Material.shininess: must be >= 0"):
            Material(shininess=-1)
        with pytest.raises(ValueError, match="Material.diffuse: must be finite"):
            Material(diffuse=(1, float("inf"), 0))
