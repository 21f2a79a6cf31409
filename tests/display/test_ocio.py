"""Tests for phonglab.display.ocio (aces and ocio displays), with PyOpenColorIO called directly as reference."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from phonglab.display import (
    ACES_CONFIG,
    display_aces,
    display_ocio,
    to_display,
)
from phonglab.display.ocio import config_path, display_colour_space
from phonglab.display.transforms import output_colour_space

with warnings.catch_warnings():
    # colour-science warns at import time about optional plotting dependencies.
    warnings.simplefilter("ignore")

import PyOpenColorIO as ocio


def _ocio_direct(rgb, source, display, view, config=ACES_CONFIG):
    cfg = ocio.Config.CreateFromFile(config)
    cpu = cfg.getProcessor(source, display, view, ocio.TRANSFORM_DIR_FORWARD).getDefaultCPUProcessor()
    pixels = np.ascontiguousarray(rgb, dtype=np.float32).reshape(-1, 3).copy()
    cpu.applyRGB(pixels)
    return pixels.reshape(rgb.shape)


class TestAces:
    RGB = np.array(
        [[0.0, 0.0, 0.0], [0.18, 0.18, 0.18], [1.0, 1.0, 1.0], [4.0, 1.0, 0.25],
         [0.02, 0.3, 0.05], [16.0, 16.0, 16.0]]
    )

    def test_rec709_sdr_view_matches_pyopencolorio(self):
        expected = _ocio_direct(
            self.RGB * 2.0, "Linear Rec.709 (sRGB)", "sRGB - Display",
            "ACES 2.0 - SDR 100 nits (Rec.709)",
        )
        out = display_aces(self.RGB, ev=1.0)
        np.testing.assert_allclose(out, np.clip(expected, 0.0, 1.0), atol=1e-4)

    def test_acescg_source_and_p3_display(self):
        expected = _ocio_direct(
            self.RGB, "ACEScg", "Display P3 - Display", "ACES 2.0 - SDR 100 nits (P3 D65)"
        )
        out = display_aces(self.RGB, working_space="acescg", encoding="display-p3")
        np.testing.assert_allclose(out, np.clip(expected, 0.0, 1.0), atol=1e-4)

    def test_is_a_tone_map(self):
        out = display_aces(self.RGB)
        # Middle grey lands well inside the range and 16x grey below white.
        assert 0.2 < out[1, 0] < 0.6
        assert out[5, 0] < 1.0

    def test_unknown_view_lists_valid_ones(self):
        with pytest.raises(ValueError, match="no view 'HDR'.*ACES 2.0 - SDR 100 nits \\(Rec.709\\)"):
            display_aces(self.RGB, ocio_view="HDR")

    def test_unknown_display_lists_valid_ones(self):
        with pytest.raises(ValueError, match="no display 'TV'.*sRGB - Display"):
            to_display(self.RGB, "aces", ocio_display="TV")


_TINY_CONFIG = """ocio_profile_version: 2
roles:
  default: lin
  scene_linear: lin
file_rules:
  - !<Rule> {name: Default, colorspace: default}
displays:
  screen:
    - !<View> {name: power, colorspace: g22}
    - !<View> {name: raw, colorspace: lin}
active_displays: []
active_views: []
colorspaces:
  - !<ColorSpace>
    name: lin
  - !<ColorSpace>
    name: g22
    from_scene_reference: !<ExponentTransform> {value: 2.2, direction: inverse}
"""


class TestUserOcioConfig:
    @pytest.fixture
    def config(self, tmp_path):
        path = tmp_path / "config.ocio"
        path.write_text(_TINY_CONFIG)
        return path

    def test_view_of_a_user_config(self, config):
        rgb = np.array([[0.25, 0.5, 2.0]])
        out = display_ocio(rgb, ocio_config=config, ocio_source="lin")
        np.testing.assert_allclose(out, [[0.25 ** (1 / 2.2), 0.5 ** (1 / 2.2), 1.0]], atol=1e-5)
        raw = to_display(rgb, "ocio", ocio_config=config, ocio_source="lin", ocio_view="raw", ev=-1)
        np.testing.assert_allclose(raw, [[0.125, 0.25, 1.0]], atol=1e-6)

    def test_unknown_view(self, config):
        with pytest.raises(ValueError, match="no view 'film'; choose one of: power, raw"):
            display_ocio(np.zeros(3), ocio_config=config, ocio_source="lin", ocio_view="film")

    def test_missing_source_lists_colour_spaces(self, config):
        with pytest.raises(ValueError, match="no colour space 'Linear Rec.709 \\(sRGB\\)'.*lin, g22"):
            display_ocio(np.zeros(3), ocio_config=config)

    def test_config_required(self, monkeypatch):
        monkeypatch.delenv("OCIO", raising=False)
        with pytest.raises(ValueError, match="needs ocio_config"):
            to_display(np.zeros(3), "ocio")

    def test_unreadable_config(self, tmp_path):
        with pytest.raises(ValueError, match="cannot load OCIO config"):
            display_ocio(np.zeros(3), ocio_config=tmp_path / "missing.ocio")


class TestOcioEnvironment:
    """``$OCIO`` names the config of the ocio and aces displays where none is given (OpenColorIO's convention)."""

    RGB = np.array([[0.25, 0.5, 2.0], [0.0, 0.01, 0.18]])

    @pytest.fixture
    def config(self, tmp_path):
        path = tmp_path / "config.ocio"
        path.write_text(_TINY_CONFIG)
        return path

    def test_config_path_precedence(self, monkeypatch):
        monkeypatch.delenv("OCIO", raising=False)
        assert config_path(None) is None and config_path(None, ACES_CONFIG) == ACES_CONFIG
        monkeypatch.setenv("OCIO", "")
        assert config_path(None, ACES_CONFIG) == ACES_CONFIG  # empty means unset
        monkeypatch.setenv("OCIO", "/env/config.ocio")
        assert config_path(None, ACES_CONFIG) == "/env/config.ocio" and config_path("given.ocio") == "given.ocio"

    def test_ocio_display_uses_the_environment(self, config, monkeypatch):
        explicit = display_ocio(self.RGB, ocio_config=config, ocio_source="lin")
        monkeypatch.setenv("OCIO", str(config))
        np.testing.assert_array_equal(display_ocio(self.RGB, ocio_source="lin"), explicit)
        monkeypatch.setenv("OCIO", str(config.parent / "missing.ocio"))
        np.testing.assert_array_equal(display_ocio(self.RGB, ocio_config=config, ocio_source="lin"), explicit)

    def test_aces_display_uses_the_environment(self, config, monkeypatch):
        monkeypatch.setenv("OCIO", "ocio://studio-config-latest")
        expected = _ocio_direct(self.RGB, "Linear Rec.709 (sRGB)", "sRGB - Display",
                                "ACES 2.0 - SDR 100 nits (Rec.709)", config="ocio://studio-config-latest")
        np.testing.assert_allclose(display_aces(self.RGB), np.clip(expected, 0, 1), atol=1e-6)
        monkeypatch.setenv("OCIO", str(config))  # a config without the ACES display: it is the one used
        with pytest.raises(ValueError, match="no display 'sRGB - Display'; choose one of: screen"):
            display_aces(self.RGB)


class TestDisplayColourSpace:
    @pytest.mark.parametrize(
        ("display", "view", "space", "interop_id"),
        [("Display P3 - Display", None, "Display P3 - Display", "srgb_p3d65_display"),
         ("Rec.2100-PQ - Display", "ACES 2.0 - HDR 1000 nits (P3 D65)", "Rec.2100-PQ - Display",
          "pq_rec2020_display"),
         ("Rec.1886 Rec.709 - Display", None, "Rec.1886 Rec.709 - Display", "g24_rec709_display"),
         ("sRGB - Display", "Raw", "Raw", "data")],
    )
    def test_builtin_config(self, display, view, space, interop_id):
        assert display_colour_space("ocio://studio-config-latest", display, view) == (space, interop_id)

    def test_a_config_without_interop_ids(self, tmp_path):
        path = tmp_path / "config.ocio"
        path.write_text(_TINY_CONFIG.replace("name: g22", "name: Rec.1886 Rec.709 - Display").replace(
            "colorspace: g22", "colorspace: Rec.1886 Rec.709 - Display"))
        assert display_colour_space(str(path), None, "power") == ("Rec.1886 Rec.709 - Display", "g24_rec709_display")
        assert display_colour_space(str(path), None, "raw") == ("lin", None)

    def test_output_colour_space_of_every_kind_of_display(self, monkeypatch):
        monkeypatch.delenv("OCIO", raising=False)
        assert output_colour_space("clip", "display-p3") == ("display-p3", "srgb_p3d65_display")
        assert output_colour_space("reinhard", "gamma2.2", white=4.0) == ("gamma2.2", "g22_rec709_display")
        assert output_colour_space("aces", "display-p3") == ("Display P3 - Display", "srgb_p3d65_display")
        assert output_colour_space("ocio", ocio_config="ocio://studio-config-latest",
                                   ocio_display="Rec.2100-HLG - Display") == ("Rec.2100-HLG - Display",
                                                                              "hlg_rec2020_display")
