"""The child process that fills numba's cache beside a first render (`phonglab._aside`)."""

import json
import os
import subprocess
import sys

import numba

from phonglab._aside import cache_is_empty, start_aside

_FIRST_RENDER = """
import itertools, json
from phonglab.render import render
from phonglab.geometry._kernel import trace_packets
from phonglab.scene import DEFAULT_SCENE, load_scene
from phonglab.shading.kernel import variant
from phonglab._aside import cache_is_empty

empty = cache_is_empty(trace_packets)
render(load_scene(DEFAULT_SCENE, {("render", "width"): 32, ("render", "height"): 18}))
variants = [variant(*flags).stats for flags in itertools.product((False, True), repeat=4)]
print(json.dumps({"empty_before": empty, "empty_after": cache_is_empty(trace_packets),
                  "trace_misses": sum(trace_packets.stats.cache_misses.values()),
                  "shading_hits": sum(sum(s.cache_hits.values()) for s in variants),
                  "shading_misses": sum(sum(s.cache_misses.values()) for s in variants)}))
"""


def _first_render(cache: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    done = subprocess.run([sys.executable, "-c", _FIRST_RENDER], capture_output=True, text=True, check=True, env=env,
                          timeout=600)
    return json.loads(done.stdout)


def test_a_first_render_loads_the_shading_kernel_that_a_child_compiled(tmp_path):
    """With numba's cache empty, render() has the shading variant compiled by a child process while it compiles
    the tracer, and loads it from the cache; once the cache is filled, no child is needed."""
    first = _first_render(str(tmp_path))
    assert first == {"empty_before": True, "empty_after": False, "trace_misses": 1, "shading_hits": 1,
                     "shading_misses": 0}
    assert _first_render(str(tmp_path))["empty_before"] is False


def _wait(function, *args) -> bool:
    aside = start_aside(function, *args)
    assert aside is not None
    return aside.wait()


def test_start_aside_runs_the_function_in_a_child_and_reports_its_failure(tmp_path):
    """The child really runs the function (it makes a folder); a function that raises there gives False."""
    folder = tmp_path / "made"
    assert _wait(os.makedirs, str(folder)) is True
    assert folder.is_dir()
    assert _wait(os.makedirs, str(folder)) is False  # FileExistsError in the child


def test_a_dispatcher_without_an_on_disk_cache_is_never_called_empty():
    """Caching off: a child could fill nothing, so none is started."""
    assert cache_is_empty(numba.njit(lambda x: x + 1)) is False
    assert cache_is_empty(object()) is False
