"""report.html (phonglab.reports.html) in a real browser: headless Chromium against phonglab's own PNGs.

A small scene is rendered once per working space (sRGB, and ACEScg so that the page's data has been
through the primaries' matrix); ``phonglab compare`` writes the page and ``phonglab display`` the PNGs it
must equal. Screenshots are taken at zoom 1, so the picture is the window's top-left W x H pixels.
"""

from __future__ import annotations

import base64
import html
import json
import re

import numpy as np
import pytest

from helpers.chromium import chromium_or_skip
from phonglab.cli.main import main
from phonglab.display import display_clip, display_linear, quantize
from phonglab.io.png import read_png
from phonglab.reports import contact
from phonglab.reports.clamp import figure_rows, read_render
from phonglab.spaces import working_space

WIDTH, HEIGHT = 48, 32

SCENE = """
[render]
width = 48
height = 32
samples = 2
colour_space = "{space}"

[camera]
position = [0, 0, 5]

[materials.warm]
diffuse = [0.9, 0.6, 0.3]
specular = [1, 1, 1]
shininess = 20

[[lights]]
type = "point"
position = [1, 2, 3]
diffuse = [2.5, 2, 1.5]
specular = [2, 2, 2]

[[objects]]
type = "sphere"
material = "warm"
"""


@pytest.fixture(scope="module")
def browser():
    return chromium_or_skip()


@pytest.fixture(scope="module", params=["sRGB", "ACEScg"])
def compared(request, tmp_path_factory):
    """(folder, the render's EXR, compare's folder) for a scene in the parameter's working space."""
    folder = tmp_path_factory.mktemp(f"html-{request.param}")
    scene = folder / "scene.toml"
    scene.write_text(SCENE.format(space=request.param))
    assert main(["render", str(scene), "-o", str(folder), "-q"]) == 0
    exr = folder / "render.exr"
    assert main(["compare", str(exr), "-o", str(folder / "cmp")]) == 0
    return folder, exr, folder / "cmp"


def display_png(folder, exr, display, ev):
    """The 8-bit PNG ``phonglab display`` writes for ``exr`` with ``display`` at ``ev`` EV, as codes."""
    name = f"{display}_{ev:g}"
    assert main(["display", str(exr), "-o", str(folder), "--name", name, "--display", display,
                 "--exposure", str(ev), "-q"]) == 0
    return read_png(folder / f"{name}.png")[0].astype(int)


def picture(browser, page, fragment):
    """The page's canvas at zoom 1: the screenshot's top-left HEIGHT x WIDTH pixels, as int codes."""
    return browser.screenshot(page, f"{fragment}&zoom=1")[:HEIGHT, :WIDTH].astype(int)


def linear_of(exr):
    """The render as the page holds it: display-linear Rec. 709 at 0 EV rounded to float32, as float64."""
    rgb, space, _ = read_render(exr)
    linear = display_linear(rgb.astype(np.float64), 0.0, working_space=space)
    return np.asarray(linear, dtype=np.float32).astype(np.float64)


class TestReportHtmlInChromium:
    @pytest.mark.parametrize("ev", [0, 1])
    def test_clip_side_equals_the_png_phonglab_display_writes(self, browser, compared, ev):
        folder, exr, cmp = compared
        expected = display_png(folder, exr, "clip", ev)
        shown = picture(browser, cmp / "report.html", f"ev={ev}&wipe=1")
        assert np.abs(shown - expected).max() <= 1
        assert (expected == 255).any() and (expected < 255).any()  # it clips, and not everywhere

    def test_exposure_in_the_hash_changes_the_picture(self, browser, compared):
        _, _, cmp = compared
        page = cmp / "report.html"
        darker, brighter = picture(browser, page, "ev=0&wipe=1"), picture(browser, page, "ev=1&wipe=1")
        assert (brighter > darker + 1).any()

    def test_display_side_is_phonglabs_own_display(self, browser, compared):
        folder, exr, cmp = compared
        expected = display_png(folder, exr, "reinhard", 1)
        shown = picture(browser, cmp / "report.html", "ev=1&wipe=0")
        assert np.abs(shown - expected).max() <= 1
        assert np.abs(shown - display_png(folder, exr, "clip", 1)).max() > 1  # not the clip side

    def test_clip_mask_overlay_equals_the_contact_sheets_mask(self, browser, compared):
        _, exr, cmp = compared
        expected = contact.channel_mask_image(linear_of(exr) * 2.0 > 1.0)
        assert np.array_equal(picture(browser, cmp / "report.html", "ev=1&overlay=mask"), expected)

    def test_heatmap_overlay_equals_the_contact_sheets_heatmap(self, browser, compared):
        _, exr, cmp = compared
        linear = linear_of(exr)
        peak = linear.max(axis=-1)
        stops = np.where(peak > 1.0, np.log2(np.maximum(peak, 1.0)), 0.0)
        top = max(contact.MIN_HEATMAP_STOPS, float(np.ceil(stops.max())))
        codes = quantize(display_clip(linear), 8)
        expected = contact.overshoot_heatmap(stops, codes, top).astype(int)
        assert np.abs(picture(browser, cmp / "report.html", "ev=0&overlay=heatmap") - expected).max() <= 1

    def test_page_loads_without_console_errors_and_counts_what_report_json_counts(self, browser, compared):
        _, _, cmp = compared
        dom, console = browser.dump_dom(cmp / "report.html", "")
        assert console == []
        assert 'data-ready="1"' in dom and "data-error" not in dom
        report = json.loads((cmp / "report.json").read_text())
        assert re.search(r'data-pixels="(\d+)"', dom).group(1) == str(report["clipped"]["pixels"])
        for name, value in figure_rows(report):
            assert f"<td>{html.escape(name)}</td><td>{html.escape(value)}</td>" in dom

    def test_probe_shows_the_pixels_linear_rgb_whether_it_clips_and_its_luminance(self, browser, compared):
        _, exr, cmp = compared
        linear = linear_of(exr) * 2.0  # at +1 EV
        y, x = np.unravel_index(np.argmax(linear[..., 0]), linear.shape[:2])
        dom, console = browser.dump_dom(cmp / "report.html", f"ev=1&probe={x},{y}")
        assert console == []
        cell = {key: re.search(rf'id="probe-{key}">([^<]*)<', dom).group(1) for key in ("xy", "rgb", "clips", "y")}
        assert cell["xy"] == f"{x}, {y}"
        np.testing.assert_allclose([float(v) for v in cell["rgb"].split()], linear[y, x], rtol=1e-5)
        over = ", ".join(c for c, v in zip("RGB", linear[y, x], strict=True) if v > 1.0)
        assert over and cell["clips"] == f"yes: {over} &gt; 1.0"
        weights = working_space("sRGB").luminance_weights
        assert float(cell["y"]) == pytest.approx(float(linear[y, x] @ weights), rel=1e-5)


class TestReportHtmlFile:
    def page_data(self, cmp):
        text = (cmp / "report.html").read_text(encoding="utf-8")
        match = re.search(r'<script type="application/json" id="data">(.*?)</script>', text, re.S)
        return text, json.loads(match.group(1))

    def test_is_self_contained(self, compared):
        text, data = self.page_data(compared[2])
        assert "://" not in text  # no network: no http(s) or file URL anywhere
        assert all(step["src"].startswith("data:image/png;base64,") for step in data["ladder"])

    def test_embeds_the_render_as_display_linear_float32(self, compared):
        _, exr, cmp = compared
        _, data = self.page_data(cmp)
        embedded = np.frombuffer(base64.b64decode(data["hdr"]), "<f4").reshape(HEIGHT, WIDTH, 3)
        np.testing.assert_array_equal(embedded, linear_of(exr))
        rgb, space, _ = read_render(exr)
        assert np.array_equal(embedded, rgb) == (space == "sRGB")  # ACEScg went through the matrix
