"""Tests for phonglab.reports.clamp on synthetic images with known clipping (and its contact sheet)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import OpenEXR
import pytest

from helpers.oiio_files import oiio_exr
from phonglab.cli.main import main
from phonglab.display import HUE_PRESERVING_DISPLAYS, display_clip, to_display
from phonglab.errors import InputError
from phonglab.io.exr import read_exr, write_exr
from phonglab.io.png import read_png
from phonglab.reports import clamp as clamp_module
from phonglab.reports import contact
from phonglab.reports.clamp import (
    compare_clamp,
    contact_image,
    delta_e2000,
    format_report_md,
    read_render,
    supersampling_difference,
    write_compare,
)
from phonglab.spaces import working_space

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import colour

REC709_Y = np.array([0.2126, 0.7152, 0.0722])

#: The seven pixels of :func:`seven_over` that exceed 1, and by how much the
#: largest channel does: 0.5, 1.0, 0.25, 2.0, 0.1, 3.0, 8.0.
OVER_PIXELS = {
    (0, 0): (1.5, 0.5, 0.5),
    (1, 3): (0.5, 2.0, 0.5),
    (2, 6): (0.5, 0.5, 1.25),
    (4, 4): (3.0, 3.0, 0.5),
    (6, 1): (1.1, 1.1, 1.1),
    (8, 8): (4.0, 0.2, 0.2),
    (9, 2): (0.5, 0.5, 9.0),
}


def seven_over() -> np.ndarray:
    """A 10 x 10 mid-grey image where exactly 7 pixels exceed 1.0."""
    image = np.full((10, 10, 3), 0.5)
    image[5, 5] = (0.0, 0.0, 0.0)
    image[3, 7] = (1.0, 1.0, 1.0)  # exactly 1 does not clip
    for (row, col), value in OVER_PIXELS.items():
        image[row, col] = value
    return image


class TestCompareClamp:
    def test_fractions(self):
        report = compare_clamp(seven_over())
        clipped = report["clipped"]
        assert clipped["pixels"] == 7
        assert clipped["fraction_any"] == pytest.approx(0.07)
        assert clipped["pixels_per_channel"] == {"R": 4, "G": 3, "B": 3}
        assert clipped["fraction_per_channel"] == pytest.approx({"R": 0.04, "G": 0.03, "B": 0.03})
        assert report["image"] == {"height": 10, "width": 10, "pixels": 100}

    def test_overshoot(self):
        over = compare_clamp(seven_over())["overshoot"]
        assert over["max"] == pytest.approx(8.0)
        assert over["max_stops"] == pytest.approx(np.log2(9.0))
        # 93 zeros and 0.1 ... 3.0, 8.0 sorted: position 0.99 * 99 = 98.01 lies
        # between 3.0 (index 98) and 8.0 (index 99): 3.0 + 0.01 * 5.0.
        assert over["p99"] == pytest.approx(3.05)

    def test_luminance_removed_above_1(self):
        image = seven_over()
        total = (image @ REC709_Y).sum()
        kept = (np.clip(image, 0.0, 1.0) @ REC709_Y).sum()
        report = compare_clamp(image)
        lost = report["luminance_removed_above_1"]
        assert lost == pytest.approx((total - kept) / total, rel=1e-4)  # no negative channels here
        # By hand: the channel excesses weighted by Rec. 709 luminance.
        excess = sum(np.maximum(np.array(v) - 1.0, 0.0) @ REC709_Y for v in OVER_PIXELS.values())
        assert lost == pytest.approx(excess / total, rel=1e-4)
        assert report["luminance_added_below_0"] == 0.0

    def test_negative_channels_are_a_separate_figure(self):
        # issue 13: pixels (-0.5, 0, 0) and (0.3, 0.3, 0.3) reported -54.9 % "lost"; nothing is above 1, and
        # raising -0.5 to 0 adds 0.5 · 0.2126 of Y = 0.3 - 0.1063 = 0.1937 in total: 54.9 %
        image = np.array([[[-0.5, 0.0, 0.0], [0.3, 0.3, 0.3]]])
        report = compare_clamp(image)
        assert report["luminance_removed_above_1"] == 0.0
        assert report["luminance_added_below_0"] == pytest.approx(0.5 * 0.2126 / (0.3 - 0.5 * 0.2126), rel=1e-3)
        assert report["luminance_added_below_0"] == pytest.approx(0.549, abs=2e-4)  # the 54.9 %

    def test_both_parts_sum_to_the_net_change(self):
        image = np.array([[[2.0, -0.25, 0.5], [0.3, 1.5, -0.1]]])
        report = compare_clamp(image)
        total = (image @ REC709_Y).sum()
        net = (total - (np.clip(image, 0.0, 1.0) @ REC709_Y).sum()) / total
        assert report["luminance_removed_above_1"] == pytest.approx((0.2126 * 1.0 + 0.7152 * 0.5) / total, rel=1e-4)
        assert report["luminance_added_below_0"] == pytest.approx((0.7152 * 0.25 + 0.0722 * 0.1) / total, rel=1e-4)
        assert report["luminance_removed_above_1"] - report["luminance_added_below_0"] == pytest.approx(net, rel=1e-4)

    def test_no_clipping(self):
        report = compare_clamp(np.full((4, 5, 3), 0.25))
        assert report["clipped"]["pixels"] == 0
        assert report["overshoot"] == {"max": 0.0, "p99": 0.0, "max_stops": 0.0}
        assert report["luminance_removed_above_1"] == report["luminance_added_below_0"] == 0.0
        assert report["hue_shift"]["delta_e2000"]["mean_clipped"] == 0.0

    def test_delta_e_against_colour_science(self):
        image = seven_over()
        clip_lin = colour.cctf_decoding(display_clip(image), function="sRGB")
        shown_lin = colour.cctf_decoding(to_display(image, "reinhard"), function="sRGB")
        space = colour.RGB_COLOURSPACES["sRGB"].copy()
        space.use_derived_transformation_matrices(True)  # phonglab derives every matrix from the primaries
        labs = [
            colour.XYZ_to_Lab(colour.RGB_to_XYZ(x, space), space.whitepoint)
            for x in (clip_lin, shown_lin)
        ]
        delta = colour.delta_E(labs[0], labs[1], method="CIE 2000")
        got = compare_clamp(image)["hue_shift"]["delta_e2000"]
        assert got["mean"] == pytest.approx(delta.mean(), rel=1e-6)
        assert got["p95"] == pytest.approx(np.percentile(delta, 95), rel=1e-6)
        assert got["max"] == pytest.approx(delta.max(), rel=1e-6)
        mask = (image > 1.0).any(axis=-1)
        assert got["mean_clipped"] == pytest.approx(delta[mask].mean(), rel=1e-6)

    def test_clip_against_itself_has_no_shift(self):
        delta = compare_clamp(seven_over(), "clip")["hue_shift"]["delta_e2000"]
        assert delta == {"mean": 0.0, "p95": 0.0, "max": 0.0, "mean_clipped": 0.0}

    def test_delta_e2000_known_pair(self):
        # White against black is L* 100 vs 0: ΔE2000 = 100 exactly.
        np.testing.assert_allclose(delta_e2000([1.0, 1.0, 1.0], [0.0, 0.0, 0.0]), 100.0, atol=1e-3)

    def test_exposure_moves_the_clip_point(self):
        # +1 EV: grey 0.5 lands exactly on 1.0 (not over); the white pixel joins the seven.
        assert compare_clamp(seven_over(), ev=1.0)["clipped"]["pixels"] == 8
        # -3 EV: only the 9.0 blue survives above 1 (9 / 8), by 0.125.
        darker = compare_clamp(seven_over(), ev=-3.0)
        assert darker["clipped"]["pixels_per_channel"] == {"R": 0, "G": 0, "B": 1}
        assert darker["overshoot"]["max"] == pytest.approx(0.125)

    def test_settings_recorded(self):
        report = compare_clamp(seven_over(), "reinhard", white=4.0, working_space="lin_rec709")
        settings = report["settings"]
        assert settings["display"] == "reinhard"
        assert settings["working_space"] == "sRGB"  # the canonical name of the space table
        assert settings["display_params"] == {"white": 4.0}
        assert report["hue_shift"]["hue_preserving"] is True
        json.dumps(report, allow_nan=False)

    def test_nan_and_inf_are_counted(self):
        image = seven_over()
        image[0, 1, 0] = np.nan
        image[2, 2, :] = np.nan
        image[7, 7, 2] = np.inf
        with pytest.raises(ValueError, match="3 pixels with NaN or infinite values .2 NaN, 1 infinite"):
            compare_clamp(image)

    def test_bad_shape(self):
        with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
            compare_clamp(np.zeros((4, 3)))

    def test_unknown_display(self):
        with pytest.raises(InputError, match="unknown display") as info:
            compare_clamp(seven_over(), "nope")
        assert info.value.key == "display"


class TestSupersampling:
    def test_one_antialiased_highlight_edge(self):
        samples = np.full((3, 4, 2, 3), 0.25)
        samples[1, 2] = [[2.0, 2.0, 2.0], [0.0, 0.0, 0.0]]
        # Clamp then average: (1 + 0) / 2 = 0.5; average then clamp: min(1, 1) = 1.
        result = supersampling_difference(samples)
        assert result["samples"] == 2
        assert result["max_abs"] == pytest.approx(0.5)
        assert result["mean_abs"] == pytest.approx(0.5 * 3 / (3 * 4 * 3))
        assert result["pixels_differing"] == 1
        assert result["fraction_pixels_differing"] == pytest.approx(1 / 12)
        expected_codes = (1.0 - colour.cctf_encoding(0.5, function="sRGB")) * 255
        assert result["max_abs_8bit"] == pytest.approx(expected_codes, rel=1e-6)

    def test_matches_numpy_on_random_samples(self):
        rng = np.random.default_rng(11)
        samples = rng.lognormal(-0.5, 1.0, (5, 6, 8, 3))
        a = np.clip(samples, 0, 1).mean(axis=2)
        b = np.clip(samples.mean(axis=2), 0, 1)
        result = supersampling_difference(samples, atol=1e-3)
        assert result["max_abs"] == pytest.approx(np.abs(a - b).max())
        assert result["mean_abs"] == pytest.approx(np.abs(a - b).mean())
        assert result["pixels_differing"] == int((np.abs(a - b) > 1e-3).any(axis=-1).sum())

    def test_no_clipping_no_difference(self):
        samples = np.random.default_rng(2).random((4, 4, 3, 3))
        result = supersampling_difference(samples)
        assert result["max_abs"] == 0.0 and result["pixels_differing"] == 0

    def test_bad_samples(self):
        samples = np.zeros((2, 2, 4, 3))
        samples[0, 0, 1, 1] = np.inf
        with pytest.raises(ValueError, match="1 pixel with NaN or infinite"):
            supersampling_difference(samples)
        with pytest.raises(ValueError, match=r"\(H, W, S, 3\)"):
            supersampling_difference(np.zeros((2, 2, 3)))


def _column_left_edges(widths):
    edges, x = [], contact.PAD
    for width in widths:
        edges.append(x)
        x += width + contact.PAD
    return edges


class TestContactSheet:
    def test_dimensions(self):
        sheet = contact_image(seven_over())
        scale = contact.scale_factor(10, 10, 192)
        assert scale == 20
        panel = 10 * scale
        height = 2 * contact.PAD + contact.LABEL_HEIGHT + panel + contact.PAD + contact.LEGEND_HEIGHT
        width = contact.PAD + 4 * (panel + contact.PAD)
        assert sheet.shape == (height, width, 3)
        assert sheet.dtype == np.uint8

    def test_panels_hold_the_displays(self):
        image = seven_over()
        sheet = contact_image(image)
        top = contact.PAD + contact.LABEL_HEIGHT
        left = _column_left_edges([200] * 4)
        clip_codes = np.floor(display_clip(image) * 255 + 0.5).astype(np.uint8)
        np.testing.assert_array_equal(sheet[top:top + 200:20, left[0]:left[0] + 200:20], clip_codes)
        mask = sheet[top:top + 200:20, left[3]:left[3] + 200:20]
        assert int((mask.max(axis=-1) > 0).sum()) == 7
        np.testing.assert_array_equal(mask[9, 2], [0, 0, 255])
        np.testing.assert_array_equal(mask[6, 1], [255, 255, 255])

    def test_labels_are_drawn(self):
        sheet = contact_image(seven_over())
        background = np.array(contact.BACKGROUND)
        for x in _column_left_edges([200] * 4):
            band = sheet[contact.PAD:contact.PAD + contact.LABEL_HEIGHT, x:x + 200]
            assert (band != background).any(axis=-1).sum() > 20


    def test_legends_are_drawn(self):
        sheet = contact_image(seven_over())
        top = contact.PAD + contact.LABEL_HEIGHT + 200 + contact.PAD
        background = np.array(contact.BACKGROUND)
        left = _column_left_edges([200] * 4)
        for i, x in enumerate(left):
            legend = sheet[top:top + contact.LEGEND_HEIGHT, x:x + 200]
            drawn = (legend != background).any(axis=-1).sum()
            assert (drawn > 100) == (i >= 2)


class TestWriteCompare:
    def test_writes_all_four(self, tmp_path):
        image = seven_over()
        samples = np.repeat(image[:, :, None], 2, axis=2)
        paths = write_compare(tmp_path / "out", image, samples=samples, provenance={"source": "t.exr"})
        assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
            "clipped.exr", "contact.png", "report.html", "report.json", "report.md",
        ]
        report = json.loads(paths["report.json"].read_text())
        expected = compare_clamp(image)
        assert report["clipped"] == expected["clipped"]
        assert report["overshoot"] == expected["overshoot"]
        assert report["supersampling"]["max_abs"] == 0.0
        assert report["settings"]["provenance"] == {"source": "t.exr"}

        md = paths["report.md"].read_text()
        assert "| pixels with any channel > 1.0 | 7 (7.00 %) |" in md
        assert "| pixels with R > 1.0 | 4 (4.00 %) |" in md

        codes, text, has_srgb = read_png(paths["contact.png"])
        np.testing.assert_array_equal(codes, contact_image(image))
        assert has_srgb and text["phonglab:display"] == "reinhard"

    def test_clipped_exr_channels(self, tmp_path):
        image = seven_over()
        paths = write_compare(tmp_path, image)
        rgb, header, layers = read_exr(paths["clipped.exr"])
        np.testing.assert_allclose(rgb, image.astype(np.float32))
        mask = layers["mask"][0][..., 0]
        assert mask.dtype == np.uint32 and int(mask.sum()) == 7
        assert mask[9, 2] == 1 and mask[3, 7] == 0
        overshoot, names = layers["overshoot"]
        assert names == ("R", "G", "B")
        np.testing.assert_allclose(overshoot[9, 2], [0.0, 0.0, 8.0])
        np.testing.assert_allclose(overshoot[4, 4], [2.0, 2.0, 0.0])
        np.testing.assert_allclose(layers["stops"][0][8, 8, 0], 2.0)
        assert "colourSpace" not in header and header["phonglab:working_space"] == "sRGB"
        assert header["colorInteropID"] == "lin_rec709_scene"
        assert header["chromaticities"] == pytest.approx(working_space("sRGB").chromaticities)

    def test_bad_input_writes_nothing(self, tmp_path):
        image = seven_over()
        image[0, 0, 0] = np.nan
        with pytest.raises(ValueError, match="1 pixel with NaN"):
            write_compare(tmp_path / "out", image)
        assert not (tmp_path / "out").exists()

    def test_failing_last_file_writes_nothing(self, tmp_path, monkeypatch):
        def broken(*args, **kwargs):
            raise OSError("disk full")

        monkeypatch.setattr(clamp_module, "write_exr", broken)
        with pytest.raises(OSError, match="disk full"):
            write_compare(tmp_path / "new" / "out", seven_over())
        assert list(tmp_path.iterdir()) == []  # not even the folders it made

    def test_failure_leaves_an_existing_folder_as_it_was(self, tmp_path, monkeypatch):
        (tmp_path / "report.json").write_text("old")
        monkeypatch.setattr(clamp_module, "write_png", lambda *args, **kwargs: 1 / 0)
        with pytest.raises(ZeroDivisionError):
            write_compare(tmp_path, seven_over())
        assert [p.name for p in tmp_path.iterdir()] == ["report.json"]
        assert (tmp_path / "report.json").read_text() == "old"

    def test_display_p3(self, tmp_path):
        # A (1, 1, 1) pixel is white on a P3 display too: it does not clip (phonglab issue 10).
        image = seven_over()
        paths = write_compare(tmp_path, image, encoding="display-p3")
        assert sorted(paths) == ["clipped.exr", "contact.png", "report.html", "report.json", "report.md"]
        report = json.loads(paths["report.json"].read_text())
        assert report["clipped"]["pixels"] == 7
        assert report["settings"]["encoding"] == "display-p3"
        p3 = working_space("Display P3")
        assert report["settings"]["luminance_weights"] == list(p3.luminance_weights)
        rgb, header, layers = read_exr(paths["clipped.exr"])
        assert header["phonglab:working_space"] == "Display P3"
        assert header["colorInteropID"] == "lin_p3d65_scene"
        assert header["chromaticities"] == pytest.approx(p3.chromaticities)
        np.testing.assert_array_equal(rgb[3, 7], [1.0, 1.0, 1.0])
        np.testing.assert_array_equal(rgb[0, 1], [0.5, 0.5, 0.5])
        assert layers["mask"][0][3, 7, 0] == 0

    def test_display_p3_from_the_command_line(self, tmp_path):
        acescg = working_space("ACEScg")
        write_exr(tmp_path / "r.exr", seven_over(), chromaticities=acescg.chromaticities,
                  interop_id=acescg.interop_id)
        assert main(["compare", str(tmp_path / "r.exr"), "-o", str(tmp_path / "cmp"), "--encoding",
                     "display-p3"]) == 0
        report = json.loads((tmp_path / "cmp" / "report.json").read_text())
        assert report["settings"]["working_space"] == "ACEScg"
        assert report["settings"]["encoding"] == "display-p3"
        _, header, _ = read_exr(tmp_path / "cmp" / "clipped.exr")
        assert header["phonglab:working_space"] == "Display P3"
        assert header["colorInteropID"] == "lin_p3d65_scene"

    @pytest.mark.parametrize("display", ["schlick1994", "tumblin1999", "normalisation", "pbr-neutral", "agx"])
    def test_hue_preserving_flag_is_the_registry_s(self, display):
        assert compare_clamp(seven_over(), display)["hue_shift"]["hue_preserving"] is (
            display in HUE_PRESERVING_DISPLAYS)

    def test_markdown_flags_non_hue_preserving_display(self):
        assert "not hue-preserving" in format_report_md(compare_clamp(seven_over(), "agx"))
        assert "not hue-preserving" not in format_report_md(compare_clamp(seven_over()))


class TestReadRender:
    def test_round_trip(self, tmp_path):
        acescg = working_space("ACEScg")
        write_exr(tmp_path / "r.exr", seven_over(), chromaticities=acescg.chromaticities,
                  interop_id=acescg.interop_id)
        rgb, space, attribute = read_render(tmp_path / "r.exr")
        np.testing.assert_allclose(rgb, seven_over())
        assert (space, attribute) == ("ACEScg", "colorInteropID")

    def test_other_tools_file_tagged_only_by_chromaticities(self, tmp_path):
        oiio_exr(tmp_path / "r.exr", seven_over(), chromaticities=working_space("ACEScg").chromaticities)
        _, header, _ = read_exr(tmp_path / "r.exr")
        assert "colorInteropID" not in header
        assert read_render(tmp_path / "r.exr")[1:] == ("ACEScg", "chromaticities")

    def test_other_tools_file_tagged_only_by_interop_id(self, tmp_path):
        oiio_exr(tmp_path / "r.exr", seven_over(), colorInteropID="lin_rec2020_scene")
        _, header, _ = read_exr(tmp_path / "r.exr")
        assert "chromaticities" not in header
        assert read_render(tmp_path / "r.exr")[1:] == ("Rec.2020", "colorInteropID")

    def test_untagged_file_is_assumed_rec709(self, tmp_path):
        oiio_exr(tmp_path / "r.exr", seven_over())
        assert read_render(tmp_path / "r.exr")[1:] == ("sRGB", None)

    @pytest.mark.parametrize(("tag", "expected"), [("acescg", "ACEScg"), ("Linear P3-D65", "Display P3"),
                                                   ("lin_rec2020_scene", "Rec.2020"), ("Adobe RGB", "sRGB")])
    def test_older_colour_space_names(self, tmp_path, tag, expected):
        # Files from before the interop ID carried only a colourSpace name; unknown names fall back to sRGB.
        path = tmp_path / "r.exr"
        channels = {c: np.full((2, 3), 0.5, np.float32) for c in "RGB"}
        OpenEXR.File({"type": OpenEXR.scanlineimage, "colourSpace": tag}, channels).write(str(path))
        assert read_render(path)[1] == expected

    def test_interop_id_comes_first(self, tmp_path):
        write_exr(tmp_path / "r.exr", seven_over(), colour_space="Linear Rec.709 (sRGB)", interop_id="lin_ap1_scene")
        assert read_render(tmp_path / "r.exr")[1] == "ACEScg"

    def test_missing_channels(self, tmp_path):
        path = tmp_path / "rg.exr"
        channels = {"R": np.zeros((2, 2), np.float32), "G": np.zeros((2, 2), np.float32)}
        OpenEXR.File({"type": OpenEXR.scanlineimage}, channels).write(str(path))
        with pytest.raises(ValueError, match="no B channel"):
            read_render(path)

    def test_nan_pixels_counted(self, tmp_path):
        path = tmp_path / "nan.exr"
        channels = {c: np.zeros((2, 3), np.float32) for c in "RGB"}
        channels["G"][0, 0] = np.nan
        channels["B"][1, 2] = np.inf
        OpenEXR.File({"type": OpenEXR.scanlineimage}, channels).write(str(path))
        with pytest.raises(ValueError, match="nan.exr has 2 pixels with NaN or infinite"):
            read_render(path)

    def test_not_an_exr(self, tmp_path):
        path = tmp_path / "x.exr"
        path.write_text("hello")
        with pytest.raises(ValueError, match="not an OpenEXR file"):
            read_render(path)
