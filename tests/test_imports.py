"""Importing phonglab stays light: heavy dependencies load only where their feature is used.

Each case runs in a fresh interpreter and reports which of the heavy modules it has imported.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("numba", "colour", "PyOpenColorIO", "trimesh", "embreex")
TEAPOT = Path(__file__).resolve().parents[1] / "src" / "phonglab" / "data" / "meshes" / "teapot.obj"


def heavy_modules_after(code: str, heavy: tuple[str, ...] = HEAVY) -> set[str]:
    """The modules of ``heavy`` that ``code`` leaves imported in a fresh interpreter."""
    report = f"import json, sys; print(json.dumps([m for m in {heavy!r} if m in sys.modules]))"
    result = subprocess.run([sys.executable, "-c", f"{code}\n{report}"], capture_output=True, text=True,
                            check=True, timeout=300)
    return set(json.loads(result.stdout.splitlines()[-1]))


@pytest.mark.parametrize("code", [
    "import phonglab, phonglab.io",
    "import phonglab.scene",
    "import phonglab.shading, phonglab.spectra, phonglab.geometry",
    "from phonglab import ShadingWeights, AOV_NAMES, LightModel, Material, PointLight",
])
def test_imports_load_no_heavy_module(code):
    assert heavy_modules_after(code) == set()


@pytest.mark.parametrize(("code", "loaded"), [
    ("import numpy as np, phonglab\n"
     "phonglab.shade(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), [phonglab.PointLight(position=(0, 0, 1))],\n"
     "               phonglab.Material())",
     {"numba"}),
    ("from phonglab.spectra import illuminant\nilluminant('D65')", {"colour"}),
    ("import numpy as np\nfrom phonglab.geometry import Box, trace\n"
     "trace([Box((0, 0, 0), (1, 1, 1))], np.array([[0.0, 0.0, 5.0]]), np.array([[0.0, 0.0, -1.0]]))",
     {"numba", "embreex"}),
    ("import numpy as np\nfrom phonglab.geometry import Sphere, trace\n"
     "trace([Sphere((0, 0, 0), 1.0)], np.array([[0.0, 0.0, 5.0]]), np.array([[0.0, 0.0, -1.0]]))",
     {"numba", "embreex"}),  # the one trace kernel links Embree's rtcIntersect16, from the library embreex ships
])
def test_features_load_only_their_dependency(code, loaded):
    assert heavy_modules_after(code) == loaded


def test_loading_a_mesh_loads_trimesh_only(tmp_path):
    stl = tmp_path / "triangle.stl"
    stl.write_text("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                   "endloop\nendfacet\nendsolid t\n")
    loaded = heavy_modules_after(f"from phonglab.geometry import load_mesh\nload_mesh({str(stl)!r})")
    assert "trimesh" in loaded
    assert loaded <= {"trimesh", "embreex"}  # trimesh's own ray module imports embreex where it is installed


def test_loading_a_plain_obj_loads_no_heavy_module():
    """The teapot (v, vn and f a//a lines) is read by phonglab.geometry.obj, not trimesh."""
    assert heavy_modules_after(f"from phonglab.geometry import load_mesh\nload_mesh({str(TEAPOT)!r})") == set()


def test_import_phonglab_loads_no_numpy():
    report = "import json, sys; print(json.dumps('numpy' in sys.modules))"
    result = subprocess.run([sys.executable, "-c", f"import phonglab\n{report}"], capture_output=True, text=True,
                            check=True, timeout=300)
    assert json.loads(result.stdout) is False


def test_loading_the_rgb_default_scene_loads_neither_colour_science_nor_trimesh():
    code = "from phonglab.scene.load import DEFAULT_SCENE, load_scene\nload_scene(DEFAULT_SCENE)"
    assert heavy_modules_after(code) == set()


def test_a_spectral_scene_loads_colour_science_when_it_is_read():
    code = ("from phonglab.scene.load import DEFAULT_SCENE, load_scene\n"
            "load_scene(DEFAULT_SCENE, {('render', 'mode'): 'spectral'})")
    assert "colour" in heavy_modules_after(code)


COMMAND_LINE_HEAVY = (*HEAVY, "numpy", "OpenEXR", "png", "phonglab.batch")
"""What building the command line's parser must not import: every command would pay for it."""


@pytest.mark.parametrize("argv", [["--version"], ["batch", "--help"], ["render", "--help"]])
def test_the_command_line_parser_and_version_load_no_numpy(argv):
    code = ("import contextlib, io\nfrom phonglab.cli import main\n"
            "with contextlib.suppress(SystemExit), contextlib.redirect_stdout(io.StringIO()):\n"
            f"    main({argv!r})")
    assert heavy_modules_after(code, COMMAND_LINE_HEAVY) == set()


def test_rendering_the_default_scene_loads_no_colour_science_ocio_or_trimesh(tmp_path):
    code = ("from phonglab.cli import main\n"
            f"assert main(['render', '--width', '8', '--height', '6', '-o', {str(tmp_path)!r}, '-q']) == 0")
    loaded = heavy_modules_after(code, (*HEAVY, "colour_hdri"))
    assert loaded <= {"numba", "embreex"} and "numba" in loaded


def test_redisplaying_an_exr_loads_no_renderer(tmp_path):
    """``phonglab display`` makes a PNG from an EXR: numpy, OpenEXR and the display path, not numba."""
    code = ("import numpy as np\nfrom phonglab.cli import main\nfrom phonglab.io.exr import write_exr\n"
            f"write_exr({str(tmp_path / 'a.exr')!r}, np.full((2, 3, 3), 0.5, np.float32))\n"
            f"assert main(['display', {str(tmp_path / 'a.exr')!r}, '-q']) == 0")
    assert heavy_modules_after(code, (*HEAVY, "phonglab.render")) == set()
