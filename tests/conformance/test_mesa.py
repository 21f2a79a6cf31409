"""phonglab's ``LightModel.opengl()`` against Mesa's fixed-function lighting (OSMesa, float framebuffer).

Three opinions take part: phonglab, Mesa (``helpers/mesa.py``, the peer under test here) and a float64
transcription of the OpenGL 2.1 equations (``helpers/gl21.py``), which checks the harness and shows where
Mesa departs from the specification.

For each of the 16 combinations of local viewer × two-sided × separate specular × clamp, 5,200
random samples: points in front of the eye, random normals (half of them facing away from any given
light, half of the samples drawn back-facing), random materials (shininess in (0, 128]), and 1 to 8
lights mixing directional (w = 0, with and without a spot cone), point and spot lights (w = 1, 2 or
0.5; exponent in [0, 128], cut-off in (0, 90] or 180; random attenuation), colours up to 2.  Also
phonglab's float32 path, and signed colours.

The random scenes avoid, by construction, the few inputs where Mesa is known to depart from the
specification (each has its own test at the end of this module):

* shininess exactly 0 (Mesa's shortcut for it is wrong with attenuated or spot lights, and two-sided
  lighting with one zero and one non-zero shininess evaluates 0^0 as 0);
* a spot cut-off of exactly 0 degrees (Mesa tests ``cos > cos(cutoff)``, the specification ``>=``).

Samples closer than ``MARGIN`` to a discontinuity of the lighting equation (n·VP = 0, where the
specular term switches on; the edge of a spot cone; a vanishing half vector) are left out of the
comparison, since float32 rounding may put them on either side; they are a tiny fraction, checked.
"""

from __future__ import annotations

import functools
import itertools
import os

import numpy as np
import pytest

from helpers import gl21, mesa

pytestmark = pytest.mark.mesa

RTOL = 3e-5
"""|phonglab − Mesa| ≤ RTOL · max(1, |Mesa|)."""
MARGIN = 2e-5
"""Samples within this distance of a discontinuity (in cosine units) are not compared."""
SAMPLES_PER_GROUP = 52
GROUPS_PER_LAYOUT = 25
LAYOUTS_PER_COMBO = 4  # 4 × 25 × 52 = 5200 samples for each of the 16 light-model combinations
LIGHT_KINDS = ("directional", "directional_spot", "point", "point_attenuated", "spot", "spot_attenuated")

COMBOS = [
    dict(local_viewer=lv, two_sided=ts, separate_specular=ss, clamp=cl)
    for lv, ts, ss, cl in itertools.product((False, True), repeat=4)
]


def combo_id(combo: dict) -> str:
    return "-".join(
        name if combo[key] else f"no_{name}"
        for key, name in (("local_viewer", "local"), ("two_sided", "two_sided"),
                          ("separate_specular", "separate"), ("clamp", "clamp"))
    )


@pytest.fixture(autouse=True)
def _mesa(gl):
    """Every test here needs the OSMesa context (skips or fails without it, see conftest)."""
    return gl


# --- phonglab adapters --------------------------------------------------------------------------------

def phonglab_lights(lights):
    from phonglab import light_from_gl

    return [light_from_gl(**light, index=i) for i, light in enumerate(lights)]


def phonglab_material(material):
    from phonglab import Material

    return Material(**mesa.material_parameters(material))


def phonglab_shade(points, normals, lights, material, back_material=None, *, global_ambient=(0.2, 0.2, 0.2),
                   local_viewer=False, two_sided=False, separate_specular=False, clamp=True, back_facing=None):
    from phonglab import LightModel, shade

    model = LightModel.opengl().replace(
        global_ambient=tuple(global_ambient), local_viewer=local_viewer, two_sided=two_sided,
        separate_specular=separate_specular, clamp="final" if clamp else "none",
    )
    points = np.asarray(points)
    points = points if points.dtype == np.float32 else points.astype(np.float64)
    normals = np.asarray(normals, dtype=points.dtype)
    # Mesa's samples are front-facing unless drawn back-facing; phonglab's default would guess from n·v.
    n = points.shape[0]
    front_facing = np.ones(n, bool) if back_facing is None else ~np.broadcast_to(np.asarray(back_facing, bool), (n,))
    return shade(points, normals, phonglab_lights(lights), phonglab_material(material),
                 model, eye=(0.0, 0.0, 0.0), view_direction=(0.0, 0.0, 1.0),
                 back_material=None if back_material is None else phonglab_material(back_material),
                 front_facing=front_facing)


# --- random scenes --------------------------------------------------------------------------------------

def f32(x):
    """Round to float32, so that Mesa and phonglab are given exactly the same numbers."""
    return np.asarray(x, dtype=np.float32).astype(np.float64)


def t32(x):
    return tuple(float(v) for v in f32(x))


def unit_vectors(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_points(rng, n):
    """Points in front of the eye (z < 0), inside a wide frustum."""
    z = rng.uniform(-15.0, -0.5, n)
    xy = rng.uniform(-0.9, 0.9, (n, 2)) * -z[:, None]
    return f32(np.column_stack([xy, z]))


def random_light(rng, kind, target):
    """glLight parameters of one light of ``kind``; spots are aimed roughly at ``target``."""
    light = dict(ambient=t32(rng.uniform(0, 1.0, 3)), diffuse=t32(rng.uniform(0, 2.0, 3)),
                 specular=t32(rng.uniform(0, 2.0, 3)))
    if kind.startswith("directional"):
        towards = unit_vectors(rng, 1)[0]
        light["position"] = (*t32(towards), 0.0)
        # Attenuation is ignored for w = 0 lights; give some anyway.
        if rng.random() < 0.5:
            light["constant_attenuation"] = float(f32(rng.uniform(0.2, 2.0)))
            light["quadratic_attenuation"] = float(f32(rng.uniform(0.0, 0.3)))
        aim = -towards
    else:
        where = np.array([rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(-16, 5)])
        w = float(rng.choice([1.0, 1.0, 1.0, 2.0, 0.5]))
        light["position"] = (*t32(where * w), w)
        aim = target - where
        if kind.endswith("attenuated"):
            k = rng.uniform([0.2, 0.0, 0.0], [1.5, 0.6, 0.15]) * (rng.random(3) < [1.0, 0.7, 0.7])
            if tuple(k) == (1.0, 0.0, 0.0):
                k[1] = 0.1
            light.update(constant_attenuation=float(f32(k[0])), linear_attenuation=float(f32(k[1])),
                         quadratic_attenuation=float(f32(k[2])))
    if kind.endswith("spot") or kind.startswith("spot"):
        aim = aim / np.linalg.norm(aim) + rng.normal(scale=0.35, size=3)
        light["spot_direction"] = t32(aim * rng.uniform(0.5, 3.0))  # any length: GL normalises it
        light["spot_exponent"] = float(f32(0.0 if rng.random() < 0.15 else rng.uniform(0.0, 128.0)))
        light["spot_cutoff"] = float(f32(90.0 if rng.random() < 0.15 else rng.uniform(1.0, 90.0)))
    return light


def random_material(rng):
    shininess = rng.uniform(0.01, 4.0) if rng.random() < 0.3 else rng.uniform(0.01, 128.0)
    return dict(ambient=t32(rng.uniform(0, 1.5, 3)), diffuse=t32(rng.uniform(0, 1.5, 3)),
                specular=t32(rng.uniform(0, 1.5, 3)), emission=t32(rng.uniform(0, 0.4, 3)),
                shininess=float(f32(shininess)))


def random_group(rng, kinds):
    n = SAMPLES_PER_GROUP
    points = random_points(rng, n)
    target = points[rng.integers(n)]
    return dict(
        points=points,
        normals=f32(unit_vectors(rng, n) * rng.uniform(0.3, 3.0, (n, 1))),  # GL_NORMALIZE makes them unit
        back_facing=rng.random(n) < 0.5,
        lights=[random_light(rng, kind, target) for kind in kinds],
        material=random_material(rng),
        back_material=random_material(rng),
        global_ambient=t32(rng.uniform(0, 0.5, 3)),
    )


def near_discontinuity(group, local_viewer):
    """(N,) bool: samples within MARGIN of a switch in the lighting equation, for any light."""
    points, normals = group["points"], gl21._unit(group["normals"])
    near = np.zeros(len(points), bool)
    for i, light in enumerate(group["lights"]):
        p = mesa.light_parameters(light, i)
        pos = np.asarray(p["position"], dtype=np.float64)
        if pos[3] == 0.0:
            vp = np.broadcast_to(gl21._unit(pos[:3]), points.shape)
        else:
            vp = gl21._unit(pos[:3] / pos[3] - points)
        near |= np.abs(np.einsum("ij,ij->i", normals, vp)) < MARGIN
        view = gl21._unit(-points) if local_viewer else np.array([0.0, 0.0, 1.0])
        near |= np.linalg.norm(vp + view, axis=-1) < 1e-3
        if p["spot_cutoff"] != 180.0:
            cos_angle = -vp @ gl21._unit(np.asarray(p["spot_direction"], dtype=np.float64))
            near |= np.abs(cos_angle - np.cos(np.radians(p["spot_cutoff"]))) < MARGIN
    return near


@functools.cache
def scene(index: int):
    """The random scene of combination ``index``, lit by Mesa: (combo, groups, Mesa colours)."""
    combo = COMBOS[index]
    rng = np.random.default_rng(20240 + index)
    groups = []
    for k in range(LAYOUTS_PER_COMBO):
        # A layout fixes the number and kinds of the lights (Mesa compiles one program per layout);
        # across two combinations the light counts run through 1..8.
        count = (index * LAYOUTS_PER_COMBO + k) % 8 + 1
        kinds = [LIGHT_KINDS[j] for j in rng.integers(len(LIGHT_KINDS), size=count)]
        groups.extend(random_group(rng, kinds) for _ in range(GROUPS_PER_LAYOUT))
    lit = [mesa.mesa_shade(g["points"], g["normals"], g["lights"], g["material"], g["back_material"],
                           global_ambient=g["global_ambient"], back_facing=g["back_facing"], **combo)
           for g in groups]
    return combo, groups, lit


def relative_error(value, reference):
    return np.abs(np.asarray(value, np.float64) - reference) / np.maximum(1.0, np.abs(reference))


def describe(group, combo, j, mine, theirs, names=("phonglab", "Mesa")):
    return (f"{combo_id(combo)} sample {j}: {names[0]} {mine} vs {names[1]} {theirs}\n"
            f"  point {group['points'][j].tolist()} normal {group['normals'][j].tolist()} "
            f"back_facing {bool(group['back_facing'][j])}\n  lights {group['lights']}\n"
            f"  material {group['material']}\n  back_material {group['back_material']}\n"
            f"  global_ambient {group['global_ambient']}")


def compare_scene(index, other, names):
    combo, groups, lit = scene(index)
    worst, worst_where, compared, skipped = 0.0, None, 0, 0
    for group, mesa_rgb in zip(groups, lit, strict=True):
        mine = other(group, combo)
        near = near_discontinuity(group, combo["local_viewer"])
        err = relative_error(mine, mesa_rgb).max(axis=-1)
        err[near] = 0.0
        compared += int((~near).sum())
        skipped += int(near.sum())
        j = int(np.argmax(err))
        if err[j] > worst:
            worst, worst_where = float(err[j]), describe(group, combo, j, mine[j], mesa_rgb[j], names)
    return combo, worst, worst_where, compared, skipped


def group_kwargs(group, combo):
    return dict(global_ambient=group["global_ambient"], back_facing=group["back_facing"], **combo)


@pytest.mark.parametrize("index", range(len(COMBOS)), ids=[combo_id(c) for c in COMBOS])
def test_phonglab_matches_mesa(index):
    def phonglab_rgb(group, combo):
        return phonglab_shade(group["points"], group["normals"], group["lights"], group["material"],
                              group["back_material"], **group_kwargs(group, combo))

    combo, worst, where, compared, skipped = compare_scene(index, phonglab_rgb, ("phonglab", "Mesa"))
    assert compared >= 5000
    assert skipped <= 0.01 * (compared + skipped)
    assert worst <= RTOL, f"max relative difference {worst:.3g} > {RTOL:g} at {where}"


@pytest.mark.parametrize("index", [0, 7, 9, 15], ids=[combo_id(COMBOS[i]) for i in (0, 7, 9, 15)])
def test_phonglab_float32_matches_mesa(index):
    """phonglab's float32 path (float32 points and normals) on the same scenes, same tolerance."""
    def phonglab_rgb(group, combo):
        rgb = phonglab_shade(group["points"].astype(np.float32), group["normals"].astype(np.float32),
                             group["lights"], group["material"], group["back_material"],
                             **group_kwargs(group, combo))
        assert rgb.dtype == np.float32
        return rgb

    combo, worst, where, compared, skipped = compare_scene(index, phonglab_rgb, ("phonglab float32", "Mesa"))
    assert compared >= 5000
    assert worst <= RTOL, f"max relative difference {worst:.3g} > {RTOL:g} at {where}"


@pytest.mark.parametrize("index", range(len(COMBOS)), ids=[combo_id(c) for c in COMBOS])
def test_mesa_matches_gl21_equations(index):
    """The harness check: Mesa, as driven here, computes the GL 2.1 equations on these scenes."""
    def reference_rgb(group, combo):
        return gl21.shade(group["points"], group["normals"], group["lights"], group["material"],
                          group["back_material"], **group_kwargs(group, combo))

    combo, worst, where, compared, skipped = compare_scene(index, reference_rgb, ("GL 2.1", "Mesa"))
    assert compared >= 5000
    assert worst <= RTOL, f"max relative difference {worst:.3g} > {RTOL:g} at {where}"


def signed(group, rng):
    """The group with negative light and material colours mixed in (GL accepts any sign)."""
    group = dict(group)
    group["lights"] = [
        {**light, **{key: t32(np.array(light[key]) * rng.choice([-1.0, 1.0], 3))
                     for key in ("ambient", "diffuse", "specular")}}
        for light in group["lights"]
    ]
    for key in ("material", "back_material"):
        group[key] = dict(group[key], emission=t32(rng.uniform(-0.5, 0.5, 3)),
                          specular=t32(rng.uniform(-1.0, 1.5, 3)))
    return group


def absolute(group):
    """The group with every colour replaced by its absolute value: the scale of float32 cancellation."""
    group = dict(group)
    group["lights"] = [
        {**light, **{key: tuple(abs(v) for v in light[key]) for key in ("ambient", "diffuse", "specular")}}
        for light in group["lights"]
    ]
    for key in ("material", "back_material"):
        group[key] = {k: (tuple(abs(c) for c in v) if k != "shininess" else v) for k, v in group[key].items()}
    group["global_ambient"] = tuple(abs(v) for v in group["global_ambient"])
    return group


@pytest.mark.parametrize("separate_specular", [False, True], ids=["single", "separate"])
@pytest.mark.parametrize("clamp", [False, True], ids=["no_clamp", "clamp"])
def test_phonglab_matches_mesa_with_signed_colours(separate_specular, clamp):
    """Negative intensities and reflectances: sums cancel, and the clamps see values below 0.

    The tolerance is relative to the same scene with all colours made positive, the magnitude that
    float32 rounding in Mesa scales with.
    """
    rng = np.random.default_rng(99 + 2 * separate_specular + clamp)
    worst, where, compared, negative = 0.0, None, 0, 0
    for layout in range(2):
        kinds = [LIGHT_KINDS[j] for j in rng.integers(len(LIGHT_KINDS), size=3 + 4 * layout)]
        for _ in range(15):
            group = signed(random_group(rng, kinds), rng)
            combo = dict(local_viewer=bool(rng.random() < 0.5), two_sided=bool(rng.random() < 0.5),
                         separate_specular=separate_specular, clamp=clamp)
            kwargs = group_kwargs(group, combo)
            args = (group["points"], group["normals"], group["lights"], group["material"], group["back_material"])
            m = mesa.mesa_shade(*args, **kwargs)
            mine = phonglab_shade(*args, **kwargs)
            a = absolute(group)
            scale = gl21.shade(a["points"], a["normals"], a["lights"], a["material"], a["back_material"],
                               **dict(group_kwargs(a, combo), clamp=False))
            err = (np.abs(mine - m) / np.maximum(1.0, scale)).max(axis=-1)
            err[near_discontinuity(group, combo["local_viewer"])] = 0.0
            compared += len(err)
            unclamped = gl21.shade(*args, **dict(kwargs, clamp=False))
            negative += int((unclamped < 0.0).any(axis=-1).sum())
            j = int(np.argmax(err))
            if err[j] > worst:
                worst, where = float(err[j]), describe(group, combo, j, mine[j], m[j])
    assert negative > 0.1 * compared  # the clamp (or its absence) meets values below 0
    assert worst <= RTOL, f"max relative difference {worst:.3g} > {RTOL:g} at {where}"


def test_scenes_exercise_every_feature():
    """The random scenes are not trivially easy: clamping bites, lights face away, spots cut, every kind appears."""
    counts, kinds_seen = set(), set()
    total = over_one = clamped = unlit = specular = in_cone = out_of_cone = spot_samples = 0
    for index in (0, 1, 8, 9):  # unclamped and clamped, infinite and local viewer
        combo, groups, lit = scene(index)
        for group, rgb in zip(groups, lit, strict=True):
            counts.add(len(group["lights"]))
            total += len(rgb)
            if combo["clamp"]:
                clamped += int((rgb == 1.0).any(axis=-1).sum())
            else:
                over_one += int((rgb > 1.0).any(axis=-1).sum())
            normals = gl21._unit(group["normals"])
            for i, light in enumerate(group["lights"]):
                kinds_seen.add((light["position"][3] == 0.0, light.get("spot_cutoff", 180.0) != 180.0))
                _, att_spot, n_dot_vp, _, _ = gl21.light_terms(group["points"], normals, light, i,
                                                               combo["local_viewer"])
                if i == 0:
                    unlit += int((n_dot_vp == 0.0).sum())
                if light.get("spot_cutoff", 180.0) != 180.0:
                    spot_samples += len(rgb)
                    in_cone += int((att_spot > 1e-3).sum())
                    out_of_cone += int((att_spot == 0.0).sum())
            _, _, secondary = gl21.shade(group["points"], group["normals"], group["lights"], group["material"],
                                         group["back_material"], parts=True,
                                         **dict(group_kwargs(group, combo), separate_specular=True))
            specular += int((secondary > 0.05).any(axis=-1).sum())
    half = total / 2
    assert counts == set(range(1, 9))
    assert kinds_seen == {(True, False), (True, True), (False, False), (False, True)}
    assert over_one > 0.2 * half and clamped > 0.2 * half  # values above 1 are common, clamping bites
    assert unlit > 0.3 * total  # many normals face away from the first light
    assert specular > 0.1 * total  # highlights matter
    assert in_cone > 0.25 * spot_samples and out_of_cone > 0.25 * spot_samples


# --- the framebuffer and the harness ---------------------------------------------------------------------

def test_context_has_a_float_framebuffer(gl):
    from OpenGL import GL

    assert gl.info.renderer
    assert gl.info.component_type == GL.GL_FLOAT
    assert gl.info.red_bits == 32
    assert gl.info.max_lights >= 8


@pytest.mark.parametrize("clamp", [False, True])
def test_clamp_off_keeps_values_outside_0_1(clamp):
    """With the clamps off, a lit colour above 1 (and an emission below 0) reaches the framebuffer intact."""
    points = np.array([[0.0, 0.0, -2.0], [0.5, -0.5, -3.0]])
    normals = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    material = dict(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(0, 0, 0), emission=(3.5, -0.75, 1.25))
    rgb = mesa.mesa_shade(points, normals, [dict(diffuse=(0, 0, 0), specular=(0, 0, 0))], material,
                          global_ambient=(0, 0, 0), clamp=clamp)
    expected = np.array([1.0, 0.0, 1.0]) if clamp else np.array([3.5, -0.75, 1.25])
    np.testing.assert_array_equal(rgb, np.broadcast_to(expected, rgb.shape).astype(np.float32))


@pytest.mark.parametrize("clamp", [False, True])
def test_separate_specular_is_clamped_per_colour_then_summed(clamp):
    """GL clamps primary and secondary colour each before the colour sum: 0.6 + min(1, 1.5) → 1.6 or 1."""
    material = dict(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1.5, 0.25, 0.0), emission=(0.6, -0.5, 0.2),
                    shininess=1.0)
    light = dict(position=(0.0, 0.0, 1.0, 0.0), ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1))
    points, normals = np.array([[0.0, 0.0, -1.0]]), np.array([[0.0, 0.0, 1.0]])
    rgb = mesa.mesa_shade(points, normals, [light], material, global_ambient=(0, 0, 0),
                          separate_specular=True, clamp=clamp)
    # primary = emission (n = VP = h, so the specular factor is 1) and secondary = specular
    expected = [1.0, 0.25, 0.2] if clamp else [2.1, -0.25, 0.2]
    np.testing.assert_allclose(rgb[0], expected, rtol=1e-6, atol=1e-7)
    reference = gl21.shade(points, normals, [light], material, global_ambient=(0, 0, 0),
                           separate_specular=True, clamp=clamp)
    np.testing.assert_allclose(rgb[0], reference[0], rtol=1e-6, atol=1e-7)


def test_points_and_triangles_give_the_same_colour():
    rng = np.random.default_rng(7)
    group = random_group(rng, ["spot_attenuated", "directional", "point"])
    kwargs = dict(global_ambient=group["global_ambient"], local_viewer=True, separate_specular=True, clamp=False)
    args = (group["points"], group["normals"], group["lights"], group["material"])
    as_points = mesa.mesa_shade(*args, primitive="point", **kwargs)
    as_triangles = mesa.mesa_shade(*args, primitive="triangle", **kwargs)
    np.testing.assert_array_equal(as_points, as_triangles)


def test_two_sided_back_faces_use_back_material_and_flipped_normal():
    rng = np.random.default_rng(11)
    group = random_group(rng, ["point_attenuated", "directional"])
    back = np.ones(SAMPLES_PER_GROUP, bool)
    rgba = mesa.mesa_shade(group["points"], group["normals"], group["lights"], group["material"],
                           group["back_material"], two_sided=True, back_facing=back, clamp=False,
                           return_alpha=True)
    assert np.all(rgba[:, 3] == mesa.BACK_ALPHA)
    front_lit_flipped = mesa.mesa_shade(group["points"], -group["normals"], group["lights"],
                                        group["back_material"], clamp=False)
    np.testing.assert_allclose(rgba[:, :3], front_lit_flipped, rtol=2e-6, atol=2e-6)


def test_shininess_zero_where_mesa_follows_the_specification():
    """Shininess 0 with lights that are neither attenuated nor spots: (n·h)^0 = 1 wherever n·VP > 0."""
    rng = np.random.default_rng(3)
    lights = [dict(position=(*unit_vectors(rng, 1)[0], 0.0), diffuse=(1, 1, 1), specular=(0.7, 0.9, 1.1)),
              dict(position=(2.0, 3.0, -1.0, 1.0), diffuse=(0.5, 0.2, 0.1), specular=(1.2, 0.4, 0.3))]
    material = dict(ambient=(0.1, 0.1, 0.1), diffuse=(0.3, 0.2, 0.1), specular=(0.5, 0.6, 0.7), shininess=0.0)
    points, normals = random_points(rng, 400), f32(unit_vectors(rng, 400))
    for local_viewer in (False, True):
        kwargs = dict(local_viewer=local_viewer, clamp=False)
        m = mesa.mesa_shade(points, normals, lights, material, **kwargs)
        np.testing.assert_allclose(m, gl21.shade(points, normals, lights, material, **kwargs), rtol=RTOL, atol=RTOL)
        np.testing.assert_allclose(phonglab_shade(points, normals, lights, material, **kwargs), m, rtol=RTOL,
                                   atol=RTOL)


# --- where Mesa departs from the OpenGL 2.1 specification -----------------------------------------------
#
# Each test pins what the specification says (gl21.py, and phonglab, which follows it) and what Mesa
# computes.  Should Mesa change, these tests fail and the note here must be revisited.

def _specular_only():
    return dict(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), emission=(0, 0, 0), shininess=0.0)


@pytest.mark.parametrize("light", [
    dict(position=(0.5, 1.0, 1.0, 1.0), constant_attenuation=0.5),
    dict(position=(0.4, 0.3, 0.0, 1.0), spot_cutoff=89.0, spot_exponent=3.0),
    dict(position=(0.2, 0.1, 1.0, 0.0), spot_direction=(0.0, 0.0, -1.0), spot_cutoff=45.0, spot_exponent=2.0),
], ids=["attenuated_point", "spot", "directional_spot"])
def test_mesa_departure_shininess_zero_with_attenuation_or_spot(light):
    """Shininess 0: the spec's specular term is att·spot·f·(n·h)^0 = att·spot wherever n·VP > 0.

    Mesa (ffvertex_prog.c, ``material_shininess_is_zero``) skips the half vector and replicates n·VP
    into every lane of the LIT operand; with an attenuated or spot light it then runs the full LIT,
    whose exponent lane now holds n·VP, so its specular factor is (n·VP)^(n·VP) instead of 1.
    """
    light = dict(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), **light)
    points = np.array([[0.0, 0.0, -2.0], [0.5, 0.3, -2.0], [1.0, 0.0, -1.0]])
    normals = f32(gl21._unit(np.array([[0.0, 0.0, 1.0], [0.3, 0.2, 1.0], [0.2, 0.9, 0.3]])))
    kwargs = dict(global_ambient=(0, 0, 0), clamp=False)
    m = mesa.mesa_shade(points, normals, [light], _specular_only(), **kwargs)[:, 0]
    spec, *_ = gl21.shade(points, normals, [light], _specular_only(), parts=True, **kwargs)
    _, att_spot, n_dot_vp, _, _ = gl21.light_terms(points, normals, light, 0, False)
    assert np.all(n_dot_vp > 0) and np.all(n_dot_vp < 0.999)
    np.testing.assert_allclose(spec[:, 0], att_spot, rtol=1e-12)  # the specification: att · spot · 1
    np.testing.assert_allclose(m, att_spot * n_dot_vp ** n_dot_vp, rtol=2e-5)  # Mesa
    assert np.all(m < att_spot * 0.999)
    np.testing.assert_allclose(phonglab_shade(points, normals, [light], _specular_only(), **kwargs)[:, 0],
                               att_spot, rtol=1e-6)


def test_mesa_departure_zero_to_the_zero_two_sided():
    """0^0 is 1 (GL 2.1 §2.1.1), so shininess 0 gives a specular factor 1 wherever n·VP > 0, even where n·h ≤ 0.

    With two-sided lighting and a non-zero back shininess, Mesa evaluates the front's (n·h)^0 with its
    generic power (LIT).  llvmpipe's compiled vertex shaders compute that power as exp2(0 · log2 0) and
    return 0 for a base of 0 (n·h clamped from below); Mesa's vertex-shader interpreter
    (``DRAW_USE_LLVM=0``) returns 1, as the specification does.
    """
    towards = gl21._unit(np.array([1.0, 0.0, 0.05]))
    normal = np.array([[0.6, 0.0, -0.8]])
    light = dict(position=(*t32(towards), 0.0), ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1))
    point = np.array([[0.0, 0.0, -2.0]])
    front = _specular_only()
    back = dict(front, shininess=5.0)
    _, _, n_dot_vp, n_dot_h, _ = gl21.light_terms(point, normal, light, 0, False)
    assert n_dot_vp[0] > 0.5 and n_dot_h[0] == 0.0  # n·h itself is negative, clamped to 0
    kwargs = dict(global_ambient=(0, 0, 0), clamp=False, two_sided=True)
    np.testing.assert_allclose(gl21.shade(point, normal, [light], front, back, **kwargs), [[1.0, 1.0, 1.0]])
    jit = os.environ.get("DRAW_USE_LLVM", "1").strip().lower() not in ("0", "n", "no", "f", "false")
    expected_mesa = 0.0 if jit else 1.0
    np.testing.assert_array_equal(mesa.mesa_shade(point, normal, [light], front, back, **kwargs),
                                  [[expected_mesa] * 3])
    # With both shininesses 0 Mesa takes its shortcut instead and agrees with the specification.
    np.testing.assert_allclose(mesa.mesa_shade(point, normal, [light], front, front, **kwargs), [[1.0, 1.0, 1.0]])
    np.testing.assert_allclose(phonglab_shade(point, normal, [light], front, back, **kwargs), [[1.0, 1.0, 1.0]])


def test_mesa_departure_spot_cutoff_zero_on_the_axis():
    """The spec's cone test is P_pliV·ŝ ≥ cos(cutoff): with cutoff 0 a sample exactly on the axis is lit.

    Mesa tests cos(cutoff) < P_pliV·ŝ (strictly), so with cutoff 0 nothing is ever lit.  (At other
    cut-offs the two differ only on the cone's surface itself.)
    """
    light = dict(position=(0.0, 0.0, 0.0, 1.0), spot_direction=(0.0, 0.0, -1.0), spot_cutoff=0.0,
                 ambient=(0, 0, 0), diffuse=(1, 1, 1), specular=(0, 0, 0))
    material = dict(ambient=(0, 0, 0), diffuse=(1, 1, 1), specular=(0, 0, 0))
    point, normal = np.array([[0.0, 0.0, -2.0]]), np.array([[0.0, 0.0, 1.0]])
    kwargs = dict(global_ambient=(0, 0, 0), clamp=False)
    np.testing.assert_array_equal(gl21.shade(point, normal, [light], material, **kwargs), [[1.0, 1.0, 1.0]])
    np.testing.assert_array_equal(mesa.mesa_shade(point, normal, [light], material, **kwargs), [[0.0, 0.0, 0.0]])
    np.testing.assert_allclose(phonglab_shade(point, normal, [light], material, **kwargs), [[1.0, 1.0, 1.0]])
