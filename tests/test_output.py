"""write_outputs: the EXR's alpha, channel names, layers or parts and camera attributes as OpenImageIO reads
them, and the PNG made from the picture composited over the background."""

import dataclasses
import json
import os
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from helpers.calls import record_calls
from phonglab.io.exr import read_exr
from phonglab.output import OutputEncoder, encode_outputs, write_outputs
from phonglab.render import render
from phonglab.scene.load import scene_from_dict

BACKGROUND = [0.3, 0.1, 0.05]


def scene(camera=None, samples=2, **output):
    """A sphere on a plane, partly against the background: 48 × 32 pixels."""
    return scene_from_dict({
        "render": {"width": 48, "height": 32, "samples": samples, "background": BACKGROUND},
        "camera": camera or {"position": [0.5, 1.0, 4.0], "look_at": [0.0, 0.2, 0.0], "fov": 40},
        "materials": {"m": {"diffuse": [0.6, 0.5, 0.4], "specular": [1, 1, 1], "shininess": 20,
                            "emission": [0.0, 0.0, 1.5]}},
        "lights": [{"type": "point", "position": [2, 3, 3]}],
        "objects": [{"type": "sphere", "radius": 0.8, "material": "m"},
                    {"type": "box", "center": [0, -0.9, 0], "size": [3, 0.2, 3], "material": "m"}],
        "output": {"name": "t", **output},
    })


def written(tmp_path, the_scene, aovs=True, **render_options):
    result = render(the_scene, aovs=aovs, **render_options)
    exr, png = write_outputs(the_scene, result, tmp_path)
    return result, exr, png


def oiio_spec(path, subimage=0):
    image = oiio.ImageInput.open(str(path))
    assert image is not None, oiio.geterror()
    try:
        assert image.seek_subimage(subimage, 0), f"no subimage {subimage}"
        return image.spec()
    finally:
        image.close()


def oiio_pixels(path, subimage=0):
    buffer = oiio.ImageBuf(str(path), subimage, 0)
    return buffer.spec(), buffer.get_pixels(oiio.FLOAT)


class TestAlphaAndBackground:
    def test_exr_over_the_background_is_what_the_png_shows(self, tmp_path):
        # The samples as the display sees them: background samples take the background colour (keep_samples).
        result, exr, _ = written(tmp_path, scene(), aovs=False, keep_samples=True)
        spec, pixels = oiio_pixels(exr)  # OpenImageIO reads the file, not phonglab
        assert spec.channelnames == ("R", "G", "B", "A") and spec.alpha_channel == 3
        background = json.loads(spec.getattribute("phonglab:background"))
        np.testing.assert_array_equal(np.float32(background), np.float32(BACKGROUND))
        composited = pixels[..., :3] + (1 - pixels[..., 3:]) * np.float32(background)
        np.testing.assert_allclose(composited, result.samples.mean(axis=2), rtol=1e-6, atol=1e-6)
        edge = (pixels[..., 3] > 0) & (pixels[..., 3] < 1)
        assert edge.any() and (pixels[..., 3] == 0).any()  # the test sees partial and empty pixels

    def test_an_exr_read_back_is_composited_like_the_render(self, tmp_path):
        from phonglab.output import read_radiance

        result, exr, _ = written(tmp_path, scene(), aovs=False)
        np.testing.assert_array_equal(read_radiance(exr).rgb, result.over_background())


class TestChannelNames:
    def test_oiio_finds_alpha_and_depth_and_no_other_bare_channel(self, tmp_path):
        _, exr, _ = written(tmp_path, scene())
        spec = oiio_spec(exr)
        names = spec.channelnames
        assert names[spec.alpha_channel] == "A" and names[spec.z_channel] == "Z"
        assert {name for name in names if "." not in name} == {"R", "G", "B", "A", "Z"}
        assert {"clipped.Y", "N.X", "P.Z", "diffuse.R", "emission.B"} <= set(names)


class TestParts:
    def test_parts_put_the_picture_alone_in_the_first_subimage(self, tmp_path):
        result, exr, _ = written(tmp_path, scene(aovs="parts"))
        beauty, aovs = oiio_spec(exr, 0), oiio_spec(exr, 1)
        assert beauty.channelnames == ("R", "G", "B", "A") and beauty.alpha_channel == 3
        assert beauty.getattribute("oiio:subimagename") == "beauty"
        assert aovs.getattribute("oiio:subimagename") == "aovs"
        assert "Z" in aovs.channelnames and "R" not in aovs.channelnames
        assert beauty.getattribute("oiio:ColorSpace") == "lin_rec709_scene"

    def test_parts_round_trip(self, tmp_path):
        result, exr, _ = written(tmp_path, scene(aovs="parts"))
        rgb, _, layers = read_exr(exr)
        np.testing.assert_array_equal(rgb, result.rgb)
        np.testing.assert_array_equal(layers["A"][0][..., 0], result.alpha)
        for name, array in result.aovs.items():
            np.testing.assert_array_equal(layers[name][0].reshape(array.shape), array, err_msg=name)

    def test_layers_are_one_part(self, tmp_path):
        _, exr, _ = written(tmp_path, scene(aovs="layers"))
        assert oiio_spec(exr).getattribute("oiio:subimages") == 1


def project(matrix, points):
    """World points (…, 3) through an Imath (row-vector) 4 × 4 matrix: (…, 3) after the divide by w."""
    homogeneous = np.concatenate([points, np.ones(points.shape[:-1] + (1,))], axis=-1) @ matrix
    return homogeneous[..., :3] / homogeneous[..., 3:]


CAMERAS = {
    "perspective": {"position": [0.5, 1.0, 4.0], "look_at": [0.0, 0.2, 0.0], "fov": 40},
    "orthographic": {"type": "orthographic", "position": [0.5, 1.0, 4.0], "look_at": [0.0, 0.2, 0.0],
                     "height": 3.0},
}


class TestCameraAttributes:
    @pytest.fixture(params=sorted(CAMERAS))
    def rendered(self, request, tmp_path):
        the_scene = scene(CAMERAS[request.param], samples=1)  # one sample: P is the hit at the pixel centre
        result, exr, _ = written(tmp_path, the_scene)
        spec = oiio_spec(exr)
        matrices = {name: np.array(spec.getattribute(name), dtype=np.float64).reshape(4, 4)
                    for name in ("worldToCamera", "worldToNDC")}
        return the_scene, result, matrices

    def test_look_at_lands_on_the_picture_centre(self, rendered):
        the_scene, _, matrices = rendered
        look_at = np.array(the_scene.camera.look_at)
        np.testing.assert_allclose(project(matrices["worldToNDC"], look_at)[:2], [0.5, 0.5], atol=1e-6)
        distance = np.linalg.norm(look_at - the_scene.camera.position)
        np.testing.assert_allclose(project(matrices["worldToCamera"], look_at), [0, 0, distance], atol=1e-5)

    def test_hit_points_land_on_their_pixels(self, rendered):
        _, result, matrices = rendered
        hit = result.alpha == 1
        rows, columns = np.nonzero(hit)
        ndc = project(matrices["worldToNDC"], result.aovs["P"][hit].astype(np.float64))
        np.testing.assert_allclose(ndc[:, 0], (columns + 0.5) / 48, atol=2e-5)
        np.testing.assert_allclose(ndc[:, 1], (rows + 0.5) / 32, atol=2e-5)

    def test_camera_space_looks_down_plus_z_with_y_up(self, rendered):
        the_scene, result, matrices = rendered
        hit = result.alpha == 1
        camera = project(matrices["worldToCamera"], result.aovs["P"][hit].astype(np.float64))
        np.testing.assert_allclose(camera[:, 2], result.aovs["Z"][hit], rtol=1e-5)  # depth along the view axis
        rows, columns = np.nonzero(hit)
        assert np.corrcoef(camera[:, 0], columns)[0, 1] > 0.9  # +x to the right
        assert np.corrcoef(camera[:, 1], rows)[0, 1] < -0.9  # +y up (rows grow downwards)


class TestExrThreads:
    def test_exr_compressed_on_every_cpu_has_the_bytes_of_one_thread(self, tmp_path):
        import OpenEXR

        the_scene, before = scene(), OpenEXR.global_thread_count()
        result = render(the_scene, aovs=True)
        try:
            OpenEXR.set_global_thread_count(1)  # a count already set is left alone
            one = write_outputs(the_scene, result, tmp_path / "one")[0].read_bytes()
            assert OpenEXR.global_thread_count() == 1
            OpenEXR.set_global_thread_count(0)
            every = write_outputs(the_scene, result, tmp_path / "every")[0].read_bytes()
            assert OpenEXR.global_thread_count() == len(os.sched_getaffinity(0))
        finally:
            OpenEXR.set_global_thread_count(before)
        assert every == one


@pytest.mark.parametrize("output", [{}, {"exr": {"half": True}, "aovs": "parts"}])
def test_encode_outputs_gives_the_bytes_write_outputs_writes(tmp_path, output):
    the_scene = scene(**output)
    result, exr, png = written(tmp_path, the_scene)
    assert encode_outputs(the_scene, result) == (exr.read_bytes(), png.read_bytes())


def test_the_half_float_clamping_warning_names_the_output_not_a_temporary(tmp_path):
    """write_outputs and encode_outputs write through temporary files; the warning names the EXR itself."""
    the_scene = scene(exr={"half": True})
    result = render(the_scene)
    result.rgb[0, 0] = 1e6  # beyond the largest half, 65504
    with pytest.warns(RuntimeWarning, match=r"^3 values outside the half-float range clamped to ±65504 in ") as caught:
        write_outputs(the_scene, result, tmp_path)
        encode_outputs(the_scene, result)
    named = [str(w.message).rsplit(" in ", 1)[1] for w in caught if w.category is RuntimeWarning]
    assert named == [str(tmp_path / "t.exr"), "t.exr"]


class TestOutputEncoder:
    """Outputs of one render: each file the bytes `encode_outputs` gives it alone, the EXR pixels compressed once
    where nothing but provenance strings of the same length differ."""

    @staticmethod
    def compressions(monkeypatch) -> list:
        """One entry per EXR that phonglab.output compresses from now on."""
        import phonglab.output

        return record_calls(monkeypatch, phonglab.output, "write_exr")

    @pytest.mark.parametrize("output, compressed", [({}, 1), ({"aovs": "parts"}, 1), ({"exr": {"half": True}}, 3)],
                             ids=["float", "two parts", "half"])
    def test_an_exposure_sweep_of_one_render(self, monkeypatch, output, compressed):
        scenes = [scene(exposure=ev, **output) for ev in (-1, 0, 1)]  # their scene_sha256 differ
        result = render(scenes[0], aovs=True)
        alone = [encode_outputs(the_scene, result) for the_scene in scenes]
        assert len({exr for exr, _ in alone}) == 3
        calls = self.compressions(monkeypatch)
        with OutputEncoder() as encoder:
            submitted = [encoder.submit(the_scene, result) for the_scene in scenes]
            assert [(exr.result(), png.result()) for exr, png in submitted] == alone
        assert len(calls) == compressed

    def test_another_render_or_a_provenance_string_of_another_length_is_compressed_again(self, monkeypatch):
        first = scene()
        longer = dataclasses.replace(first, source=Path("a-longer-name.toml"))
        result, again = render(first), render(first)
        alone = [encode_outputs(first, result), encode_outputs(longer, result), encode_outputs(first, again)]
        calls = self.compressions(monkeypatch)
        with OutputEncoder() as encoder:
            submitted = [encoder.submit(first, result), encoder.submit(longer, result), encoder.submit(first, again)]
            assert [(exr.result(), png.result()) for exr, png in submitted] == alone
        assert len(calls) == 3
