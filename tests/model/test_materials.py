"""Material: OpenGL's defaults, validation, and the classic material table."""

import pytest

from phonglab import Material
from phonglab.errors import InputError
from phonglab.materials import GL_MATERIALS


class TestMaterial:
    def test_gl_defaults(self):
        material = Material()
        assert material.ambient == (0.2, 0.2, 0.2)
        assert material.diffuse == (0.8, 0.8, 0.8)
        assert material.specular == material.emission == (0.0, 0.0, 0.0)
        assert material.shininess == 0.0

    @pytest.mark.parametrize(
        ("changes", "key", "reason"),
        [
            ({"shininess": -1}, "shininess", "must be >= 0"),
            ({"diffuse": (1, float("inf"), 0)}, "diffuse", "must be finite"),
            ({"emission": "red"}, "emission", "expected an array of 3 numbers"),
        ],
    )
    def test_bad_values_name_the_parameter(self, changes, key, reason):
        with pytest.raises(InputError) as caught:
            Material(**changes)
        assert (caught.value.key, caught.value.reason, caught.value.value) == (key, reason, changes[key])


def test_gl_table_shininess_is_fraction_of_128():
    assert GL_MATERIALS["gold"].shininess == pytest.approx(0.4 * 128)
    assert GL_MATERIALS["white rubber"].specular == (0.7, 0.7, 0.7)
