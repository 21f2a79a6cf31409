"""The Python side of the workflow (issue 14, part 2): the README's scene-in-code example runs and its TOML is
the scene, and a RenderResult shows itself in a notebook as the PNG the render writes."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import numpy as np

from phonglab.output import write_outputs
from phonglab.render import render
from phonglab.scene import DEFAULT_SCENE, load_scene, scene_from_toml

README = Path(__file__).resolve().parent.parent / "README.md"


def readme_example() -> str:
    """The code block under the README's "A scene in code"."""
    match = re.search(r"^### A scene in code\n.*?^```python\n(.*?)^```", README.read_text(encoding="utf-8"),
                      re.S | re.M)
    assert match, "README has no 'A scene in code' example"
    return match.group(1)


def test_the_readme_example_runs_and_prints_its_scene(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    printed = io.StringIO()
    namespace: dict = {}
    with contextlib.redirect_stdout(printed):
        exec(compile(readme_example(), "README.md", "exec"), namespace)
    assert len(readme_example().strip().splitlines()) <= 16
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["gold.exr", "gold.png"]
    result, scene = namespace["result"], namespace["scene"]
    assert result.rgb.shape == (240, 320, 3) and result.rgb.max() > 0.0
    loaded = scene_from_toml(printed.getvalue().encode(), label="printed")
    assert np.array_equal(render(loaded).rgb, result.rgb)
    assert dataclasses_equal(loaded, scene)


def dataclasses_equal(loaded, scene) -> bool:
    """Equal but for where the scene came from."""
    return (loaded.camera, loaded.materials, loaded.lights, loaded.objects, loaded.render, loaded.output) == \
        (scene.camera, scene.materials, scene.lights, scene.objects, scene.render, scene.output)


def test_repr_png_is_the_png_the_render_writes(tmp_path):
    scene = load_scene(DEFAULT_SCENE, {("render", "width"): 40, ("render", "height"): 24,
                                       ("output", "exposure"): 1.5, ("output", "display"): "agx",
                                       ("output", "png", "bits"): 16})
    result = render(scene)
    _, png = write_outputs(scene, result, tmp_path)
    shown = result._repr_png_()
    assert shown.startswith(b"\x89PNG\r\n\x1a\n")
    assert shown == png.read_bytes()
