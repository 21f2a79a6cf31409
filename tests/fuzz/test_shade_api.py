"""shade() called as a hostile user would: every call either returns a finite result or names its argument.

Each example draws tiny arrays and lights, materials, weights and options from a pool of hostile values
(NaN, ±inf, −0, subnormals, 1e-200, 1e20, 1e38, 1e300, wrong shapes and types). The outcome must be one of

- a result of shape ``points.shape`` in the samples' dtype, finite, and the same when computed again;
- an `InputError`, ``TypeError`` or ``ValueError`` whose key (or message) starts with the argument's name.

Never IndexError, AttributeError, SystemError, a warning, or NaN/inf output. The seed is fixed (derandomized),
so a failure reproduces with the same pytest command; hypothesis prints the falsifying example.
"""

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, seed, settings
from hypothesis import strategies as st

from phonglab import AmbientLight, DirectionalLight, LightModel, Material, PointLight, SpotLight, shade
from phonglab.errors import InputError
from phonglab.shading import ShadingWeights, rgb_weights

EXAMPLES = 900
"""Examples per run: about 700 of them call shade() (the issue asks for at least 600 calls), the others end
in a light's or material's constructor refusing a hostile value."""

PARAMETERS = {"points", "normals", "lights", "material", "materials", "model", "eye", "view_direction",
              "back_material", "aovs", "material_ids", "front_facing", "weights"}
"""The argument names an error may start with (``materials[i]``: `LightModel.check_limits`' rows)."""

HOSTILE = [0.0, -0.0, 1.0, -1.0, 0.5, 1e-200, 5e-324, 1e-44, 1e20, 1e38, 1e300, np.nan, np.inf, -np.inf]



def mostly(good, bad, one_in=8):
    """``good``, and ``bad`` once in ``one_in`` draws: hostile enough to find faults, sane enough to shade."""
    # not at 0 or one_in - 1: hypothesis draws the ends of a range far more often than the middle
    return st.integers(0, one_in - 1).flatmap(lambda i: bad if i == one_in // 2 else good)


numbers = mostly(st.floats(0.0, 2.0), st.sampled_from(HOSTILE), one_in=4)
triples = st.lists(numbers, min_size=3, max_size=3)
sane = st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3)
colours = mostly(sane, triples)


@st.composite
def sample_arrays(draw, n):
    """(n, 3) arrays, mostly sane, sometimes with one hostile entry, another dtype or shape."""
    dtype = draw(mostly(st.sampled_from([np.float32, np.float64]), st.sampled_from([np.int64, object])))
    shape = draw(mostly(st.sampled_from([(n, 3), (1, n, 3)]), st.sampled_from([(n, 2), (3,), ()])))
    size = int(np.prod(shape))
    nonzero = st.floats(-2.0, 2.0).map(lambda x: x or 0.7)  # hypothesis favours 0: all-zero normals otherwise
    values = np.array(draw(st.lists(nonzero, min_size=size, max_size=size)), dtype=np.float64)
    if size and draw(st.integers(0, 4)) == 2:
        values[draw(st.integers(0, size - 1))] = draw(st.sampled_from(HOSTILE))
    if draw(st.integers(0, 19)) == 10:
        return draw(st.sampled_from([None, "points", [[1, 2], [3]], {"x": 1}]))
    with np.errstate(over="ignore", invalid="ignore"):
        return values.reshape(shape).astype(dtype)


def lights_from(draw):
    """A list of lights built from hostile parameters (a constructor's `InputError` ends the example)."""
    lights = []
    kinds = mostly(st.sampled_from(["ambient", "directional", "point", "spot"]), st.just("junk"), one_in=12)
    for kind in draw(st.lists(kinds, max_size=3)):
        colour = lambda: draw(colours)  # noqa: E731
        if kind == "ambient":
            lights.append(AmbientLight(colour()))
        elif kind == "directional":
            lights.append(DirectionalLight(colour(), colour(), colour(), colour()))
        elif kind == "point":
            attenuation = draw(mostly(st.just([1.0, 0.0, 0.0]), triples, one_in=6))
            lights.append(PointLight(colour(), colour(), colour(), colour(), attenuation))
        elif kind == "spot":
            lights.append(SpotLight(colour(), colour(), draw(st.sampled_from([10.0, 45.0, 90.0, 180.0, 200.0])),
                                    draw(numbers), draw(mostly(st.just([1.0, 0.0, 0.0]), triples, one_in=6)),
                                    colour(), colour(), colour()))
        else:
            lights.append(draw(st.sampled_from(["sun", None, 3.0])))
    return draw(mostly(st.sampled_from([lights, tuple(lights)]), st.sampled_from([None, lights[0] if lights else 7])))


def material_from(draw):
    """A material, a list of them, or something that is not one."""
    make = lambda: Material(*(draw(colours) for _ in range(4)), shininess=draw(numbers))  # noqa: E731
    choice = draw(st.integers(0, 9))
    if choice < 6:
        return make()
    if choice < 9:
        return [make() for _ in range(draw(st.integers(0, 3)))]
    return draw(st.sampled_from([None, {"diffuse": [1, 1, 1]}, "gold"]))


def weights_from(draw, materials, lights):
    """None, or weights shaped for (about) the given materials and lights, or not weights at all."""
    choice = draw(st.integers(0, 9))
    if choice < 6:
        return None
    if choice == 7:
        return draw(st.sampled_from([{}, [1, 2, 3], "weights"]))
    count = len(materials) if isinstance(materials, list) else 1
    shaded = [light for light in lights if not isinstance(light, AmbientLight)]
    m = 2 * count + draw(st.sampled_from([0, 0, 0, -1, 1]))
    k = len(shaded) + draw(st.sampled_from([0, 0, 0, -1, 1]))
    m, k = max(m, 0), max(k, 0)
    base = rgb_weights([Material()] * m, [DirectionalLight((0, 0, -1))] * k, [], LightModel.slides())
    scale = draw(st.sampled_from([1.0, 1.0, 1e20, 1e300, np.nan, -1.0]))
    with np.errstate(over="ignore", invalid="ignore"):
        return ShadingWeights(base.ambient * scale, base.diffuse, base.specular, base.emission, base.global_ambient,
                              base.shininess * draw(st.sampled_from([1.0, 1.0, -1.0, np.inf])))


def named(error):
    """The name an error starts with: its key's first part, else its message's first word."""
    text = error.key if isinstance(error, InputError) and error.key else str(error)
    match = re.match(r"[a-z_]+", text)
    return match[0] if match else text


def starts_with_parameter(error):
    """Whether the error names an argument of shade first."""
    return named(error) in PARAMETERS


@seed(20261313)
@settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.data())
def test_shade_returns_finite_output_or_names_its_argument(data):
    draw = data.draw
    n = draw(st.integers(0, 4))
    try:
        lights = lights_from(draw)
        material = material_from(draw)
    except InputError as error:  # a hostile value refused by a light's or material's constructor
        assert error.key, error
        event("refused by a constructor")
        return
    arguments = dict(
        points=draw(sample_arrays(n)), normals=draw(sample_arrays(n)), lights=lights, material=material,
        model=draw(mostly(st.sampled_from([None, LightModel.slides(), LightModel.opengl(),
                                           LightModel.opengl(two_sided=True),
                                           LightModel.slides(local_viewer=True, specular="blinn")]),
                          st.just("opengl"), one_in=20)),
        eye=draw(colours), view_direction=draw(mostly(st.just([0, 0, 1]), triples)),
        aovs=draw(mostly(st.booleans(), st.just("yes"), one_in=20)),
        weights=weights_from(draw, material, lights if isinstance(lights, (list, tuple)) else []),
    )
    if isinstance(material, list) and len(material) > 1:
        points = arguments["points"]
        leading = points.shape[:-1] if isinstance(points, np.ndarray) else (n,)
        arguments["material_ids"] = draw(st.sampled_from([
            np.zeros(leading, dtype=np.int64), np.full(leading, len(material), dtype=np.int64),
            np.zeros(leading), [[0], [1, 0]]]))
    try:
        result = shade(**arguments)
    except (TypeError, ValueError) as error:
        assert starts_with_parameter(error), f"{type(error).__name__}: {error}"
        event(f"refused: {type(error).__name__} {named(error)}")
        return
    radiance = result[0] if arguments["aovs"] else result
    points = arguments["points"]
    assert radiance.shape == points.shape
    assert radiance.dtype == np.result_type(points.dtype, arguments["normals"].dtype)
    assert np.isfinite(radiance).all(), radiance
    if arguments["aovs"]:
        assert all(np.isfinite(term).all() for term in result[1].values())
    event("accepted")
    again = shade(**arguments)
    np.testing.assert_array_equal(again[0] if arguments["aovs"] else again, radiance)


@pytest.mark.parametrize("normal", [1e-200, 1e200])
def test_normals_out_of_range_are_refused_not_indexed(normal):
    # the issue's reproducer: normals of 1e-200 raised IndexError from the counters' bookkeeping
    with pytest.raises(InputError) as caught:
        shade(np.zeros((3, 3)), np.full((3, 3), normal), [PointLight((0, 0, 1))], Material())
    assert caught.value.key == "normals"
