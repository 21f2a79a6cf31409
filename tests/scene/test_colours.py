"""Spectral scene files: colour sources, the RGB stand-ins, errors naming the key, and spectral renders."""

import re

import numpy as np
import pytest

from phonglab.io.exr import read_exr
from phonglab.output import write_outputs
from phonglab.render import render
from phonglab.scene import DEFAULT_SCENE, SceneError, load_scene, scene_from_dict
from phonglab.spectra import Spectrum

BASE = {
    "render": {"width": 24, "height": 16, "samples": 1, "mode": "spectral"},
    "camera": {"position": [0, 0, 4]},
    "materials": {"m": {"diffuse": [0.5, 0.4, 0.3], "ambient": [0, 0, 0]}},
    "lights": [{"type": "directional", "direction": [0, 0, -1]}],
    "objects": [{"type": "sphere", "material": "m"}],
}


def scene(changes=None, **sections):
    data = {key: (value.copy() if isinstance(value, dict) else list(value)) for key, value in BASE.items()}
    for key, value in sections.items():
        data[key] = value
    for (section, key), value in (changes or {}).items():
        data[section] = dict(data[section], **{key: value})
    return scene_from_dict(data, label="scene.toml")


class TestColourSources:
    def test_named_and_table_sources(self, tmp_path):
        csv = tmp_path / "lamp.csv"
        csv.write_text("".join(f"{nm},{1 + (nm - 360) / 420}\n" for nm in range(350, 800, 10)))
        data = dict(BASE, lights=[
            {"type": "directional", "direction": [0, 0, -1], "diffuse": "D65"},
            {"type": "point", "position": [1, 1, 1], "diffuse": {"blackbody": 3000, "intensity": 2.0}},
            {"type": "point", "position": [1, 1, 1], "diffuse": {"csv": "lamp.csv", "normalise": True}},
            {"type": "point", "position": [1, 1, 1], "diffuse": {"samples": [[300, 1], [900, 1]]}},
            {"type": "ambient", "colour": {"illuminant": "FL2", "intensity": 0.1}},
        ], materials={"m": {"diffuse": "BabelColor Average/dark skin", "specular": {"rgb": [0.2, 0.3, 0.4]}}})
        parsed = scene_from_dict(data, label="scene.toml", folder=tmp_path)
        spectral = parsed.spectral
        assert isinstance(spectral.lights[0].diffuse, Spectrum)
        assert spectral.lights[1].diffuse.name.startswith("blackbody") or isinstance(spectral.lights[1].diffuse,
                                                                                     Spectrum)
        assert isinstance(spectral.materials[0].diffuse, Spectrum)
        assert spectral.materials[0].specular == (0.2, 0.3, 0.4)
        # the RGB stand-ins: D65 on a white reflector is the working space's white, RGB (1, 1, 1)
        np.testing.assert_allclose(parsed.lights[0].diffuse, (1, 1, 1), atol=1e-6)
        # a blackbody scaled to luminance 2 has Y = 2
        r, g, b = parsed.lights[1].diffuse
        assert 0.2126 * r + 0.7152 * g + 0.0722 * b == pytest.approx(2.0, rel=1e-3)
        assert parsed.lights[1].diffuse[0] > parsed.lights[1].diffuse[2]  # 3000 K is reddish

    def test_rgb_mode_uses_the_stand_ins(self):
        rgb = scene({("render", "mode"): "rgb"}, lights=[{"type": "directional", "direction": [0, 0, -1],
                                                          "diffuse": "A"}])
        assert rgb.spectral is None
        assert rgb.lights[0].diffuse[0] > rgb.lights[0].diffuse[2]

    def test_working_space_and_observer(self):
        parsed = scene({("render", "colour_space"): "ACEScg"})
        assert parsed.render.colour_space == "ACEScg"
        parsed = scene_from_dict(dict(BASE, render=dict(BASE["render"], spectral={"observer": "CIE 1964 10°",
                                                                                  "step": 10.0})))
        assert len(parsed.spectral.colorimetry.grid) == 43


BAD = [
    ({"lights": [{"type": "point", "position": [0, 0, 1], "diffuse": "D66"}]}, "lights[0].diffuse", "D66",
     r"^unknown illuminant \(did you mean 'D65'"),
    ({"lights": [{"type": "point", "position": [0, 0, 1], "diffuse": {"illuminant": "D66"}}]},
     "lights[0].diffuse.illuminant", "D66", r"^unknown illuminant \(did you mean 'D65'"),
    ({"materials": {"m": {"diffuse": "BabelColor Average/dark skinn"}}}, "materials.m.diffuse",
     "BabelColor Average/dark skinn", r"dark skin"),
    ({"materials": {"m": {"diffuse": [1.5, 0.2, 0.2]}}}, "materials.m.diffuse", None, r"1.5"),
    ({"lights": [{"type": "point", "position": [0, 0, 1], "diffuse": [-1, 0, 0]}]}, "lights[0].diffuse", None,
     r"negative"),
    ({"lights": [{"type": "point", "position": [0, 0, 1], "diffuse": {"rgb": [1, "x", 0]}}]},
     "lights[0].diffuse.rgb", [1, "x", 0], r"^expected an array of 3 numbers$"),
    ({"lights": [{"type": "point", "position": [0, 0, 1], "diffuse": {"samples": [[400, 1], [780, 1]]}}]},
     "lights[0].diffuse", None, r"covers 400"),
    ({"lights": [{"type": "point", "position": [0, 0, 1], "diffuse": {"samples": [[360, 1], [500, -1],
                                                                                  [780, 1]]}}]},
     "lights[0].diffuse", None, r">= 0"),
    ({"lights": [{"type": "point", "position": [0, 0, 1], "diffuse": {"bogus": 1}}]}, "lights[0].diffuse.bogus",
     None, r"^unknown key in a colour table"),
    ({"lights": [{"type": "point", "position": [0, 0, 1], "diffuse": {"illuminant": "A", "blackbody": 3}}]},
     "lights[0].diffuse", {"illuminant": "A", "blackbody": 3}, r"^a colour table needs exactly one"),
    ({"lights": [{"type": "point", "position": [0, 0, 1], "diffuse": 3}]}, "lights[0].diffuse", 3,
     r"^expected \[r, g, b\]"),
    ({"render": dict(BASE["render"], colour_space="AdobeRGB")}, "render.colour_space", None, r"."),
    ({"render": dict(BASE["render"], spectral={"upsampling": "Smits 1999"})}, "render.spectral.upsampling",
     "Smits 1999", r"^must be one of"),
    ({"render": dict(BASE["render"], spectral={"step": 0})}, "render.spectral.step", 0, r"^must be >= 0.1"),
    ({"render": dict(BASE["render"], spectral={"white": [1, 1, 1]})}, "render.spectral.white", [1, 1, 1],
     r"^expected a spectrum$"),
    ({"render": dict(BASE["render"], spectral={"white": {"blackbody": -5}})}, "render.spectral.white.blackbody",
     -5, r"> 0 K"),
]


@pytest.mark.parametrize(("sections", "key", "value", "reason"), BAD)
def test_bad_spectral_input_error_carries_key_and_value(sections, key, value, reason):
    with pytest.raises(SceneError) as caught:
        scene(**sections)
    error = caught.value
    assert (error.source, error.key) == ("scene.toml", key)
    assert value is None or error.value == value
    assert re.search(reason, error.reason), error.reason
    assert str(error).startswith(f"scene.toml: {key}: ")


def test_mallett_needs_srgb_names_the_upsampling_key():
    with pytest.raises(SceneError, match=r"^scene.toml: render.spectral.upsampling: .*'Mallett 2019' works in "
                                         r"sRGB only"):
        scene(render=dict(BASE["render"], colour_space="ACEScg", spectral={"upsampling": "Mallett 2019"}))


def test_bad_csv_names_file_and_row(tmp_path):
    (tmp_path / "bad.csv").write_text("360,1\n500,x\n780,1\n")
    data = dict(BASE, lights=[{"type": "point", "position": [0, 0, 1], "diffuse": {"csv": "bad.csv"}}])
    with pytest.raises(SceneError, match=r"^s.toml: lights\[0\].diffuse(.csv)?: .*bad.csv.*2"):
        scene_from_dict(data, label="s.toml", folder=tmp_path)


class TestSpectralRenders:
    def test_grey_and_white_spectral_equals_rgb(self):
        data = dict(BASE, materials={"m": {"ambient": [0.1, 0.1, 0.1], "diffuse": [0.4, 0.4, 0.4],
                                           "specular": [0.5, 0.5, 0.5], "shininess": 20}},
                    lights=[{"type": "point", "position": [1, 2, 3], "diffuse": [2, 2, 2],
                             "specular": [1, 1, 1], "ambient": [0.3, 0.3, 0.3]},
                            {"type": "ambient", "colour": [0.2, 0.2, 0.2]}])
        spectral = render(scene_from_dict(data)).rgb
        rgb = render(scene_from_dict(dict(data, render=dict(BASE["render"], mode="rgb")))).rgb
        np.testing.assert_allclose(spectral, rgb, rtol=1e-5, atol=1e-6)

    def test_metameric_illuminant_changes_colour(self):
        # same material under an RGB white light and under illuminant A: A is warmer
        d65 = render(scene(lights=[{"type": "directional", "direction": [0, 0, -1], "diffuse": "D65"}])).rgb
        a = render(scene(lights=[{"type": "directional", "direction": [0, 0, -1], "diffuse": "A"}])).rgb
        centre = (8, 12)
        assert a[centre][0] / a[centre][2] > 1.5 * d65[centre][0] / d65[centre][2]

    def test_exr_chromaticities_follow_the_working_space(self, tmp_path):
        parsed = scene({("render", "colour_space"): "Rec.2020"})
        write_outputs(parsed, render(parsed), tmp_path)
        _, header, _ = read_exr(tmp_path / "render.exr")
        assert header["colorInteropID"] == "lin_rec2020_scene" and header["phonglab:working_space"] == "Rec.2020"
        np.testing.assert_allclose(header["chromaticities"][:2], (0.708, 0.292), atol=1e-6)


def test_default_spectral_scene_loads():
    parsed = load_scene(DEFAULT_SCENE.with_name("default_spectral.toml"))
    assert parsed.render.mode == "spectral" and parsed.spectral is not None
    assert parsed.output.name == "default_spectral"
