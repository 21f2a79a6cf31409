"""shade(): the Phong model evaluated at arbitrary surface samples — the only hot loop.

Per sample p with unit normal n and light i, the slides write

    colour = E + G_a·R_a + Σ_i att_i · spot_i · (R_a·I_a,i + R_d·(n·d_i)·I_d,i + R_s·f_i·(r_i·v)^σ·I_s,i)

with d_i the unit vector from p to light i, r_i = 2(n·d_i)n − d_i (or ĥ_i = (d_i + v)/‖d_i + v‖ with n·ĥ_i for
Blinn), v the unit vector towards the viewer, f_i = 1 where n·d_i > 0 and 0 elsewhere (diffuse and specular
are 0 for light behind the surface), att_i = 1/(k_c + k_l‖p−l‖ + k_q‖p−l‖²) for positional lights (1 for
directional ones) and spot_i = (s·(p−l)/‖p−l‖)^τ inside the cone, 0 outside, 1 for cut-off 180.

The kernel never sees RGB products directly: it takes per-(material, light, term) weights W[m, i] (R ⊙ I in
RGB mode; an integrated product spectrum in spectral mode), so the same loop serves both.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from ._fastmath import like, power, select
from .._validate import as_direction, as_triple
from ..model.lights import GL_SPOT_EXPONENT_MAX, AmbientLight, DirectionalLight, PointLight, SpotLight
from ..model.materials import GL_SHININESS_MAX, Material
from ..model.light_model import LightModel

__all__ = ["shade", "ShadingWeights", "rgb_weights", "pack_lights", "AOV_NAMES"]

AOV_NAMES = ("emission", "ambient", "diffuse", "specular")
"""Per-term buffers returned by ``shade(..., aovs=True)``, in this order; they sum to the unclamped total."""

# Columns of the packed light table (one row per non-ambient light).
_POSITIONAL, _X, _Y, _Z, _SX, _SY, _SZ, _COS_CUTOFF, _EXPONENT, _KC, _KL, _KQ, _HAS_SPOT = range(13)
_LIGHT_COLUMNS = 13

# Flags passed to the kernel.
_BLINN, _LOCAL_VIEWER, _TWO_SIDED, _SEPARATE, _CLAMP, _WRITE_AOVS = range(6)

# Counters the kernel fills (a sample with a problem is shaded black and counted).
_BAD_INPUT, _ZERO_NORMAL, _ZERO_ATTENUATION = range(3)

_FASTMATH = {"nsz", "arcp", "contract", "reassoc"}


@dataclass(frozen=True)
class ShadingWeights:
    """Per-(material, light, term) weights fed to the kernel, in the working space.

    ``M`` materials (front ones first, then their back materials), ``L`` non-ambient lights.

    Attributes
    ----------
    ambient, diffuse, specular
        (M, L, 3): R_a ⊙ I_a, R_d ⊙ I_d, R_s ⊙ I_s for each material and light.
    emission
        (M, 3): E.
    global_ambient
        (M, 3): R_a ⊙ (global ambient + Σ ambient lights).
    shininess
        (M,): σ.
    """

    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    emission: np.ndarray
    global_ambient: np.ndarray
    shininess: np.ndarray


def pack_lights(lights: Sequence[object], dtype=np.float64) -> tuple[np.ndarray, list[object], list[AmbientLight]]:
    """Split lights into the kernel's geometry table and the ambient lights.

    Returns
    -------
    table
        (L, 13) array: positional flag, position (or unit direction towards the light), unit spot axis,
        cos δ, τ, k_c, k_l, k_q, has-spot flag.
    shaded
        The L non-ambient lights, in table order.
    ambient
        The `AmbientLight` instances.
    """
    rows, shaded, ambient = [], [], []
    for index, light in enumerate(lights):
        if isinstance(light, AmbientLight):
            ambient.append(light)
            continue
        row = np.zeros(_LIGHT_COLUMNS)
        if isinstance(light, DirectionalLight):
            row[_X : _Z + 1] = [-c for c in light.direction]
            row[_KC] = 1.0
        elif isinstance(light, (PointLight, SpotLight)):
            row[_POSITIONAL] = 1.0
            row[_X : _Z + 1] = light.position
            row[_KC : _KQ + 1] = light.attenuation
            if isinstance(light, SpotLight) and light.cutoff != 180.0:
                row[_HAS_SPOT] = 1.0
                row[_SX : _SZ + 1] = light.direction
                row[_COS_CUTOFF] = light.cos_cutoff
                row[_EXPONENT] = light.exponent
        else:
            raise TypeError(f"lights[{index}]: expected a light, got {light!r}")
        rows.append(row)
        shaded.append(light)
    table = np.array(rows, dtype=dtype).reshape(len(rows), _LIGHT_COLUMNS)
    return table, shaded, ambient


def rgb_weights(
    materials: Sequence[Material], shaded: Sequence[object], ambient: Sequence[AmbientLight], model: LightModel
) -> ShadingWeights:
    """The RGB weights: each term's material reflectance times the light intensity, per channel."""
    def colours(objects, name):
        return np.array([getattr(o, name) for o in objects], dtype=np.float64).reshape(len(objects), 3)

    ambient_total = np.asarray(model.global_ambient) + colours(ambient, "colour").sum(axis=0)
    r_a = colours(materials, "ambient")
    return ShadingWeights(
        ambient=r_a[:, None, :] * colours(shaded, "ambient")[None],
        diffuse=colours(materials, "diffuse")[:, None, :] * colours(shaded, "diffuse")[None],
        specular=colours(materials, "specular")[:, None, :] * colours(shaded, "specular")[None],
        emission=colours(materials, "emission"),
        global_ambient=r_a * ambient_total,
        shininess=np.array([m.shininess for m in materials], dtype=np.float64),
    )


_BLOCK = 128
"""Samples per block. The kernel copies a block into per-component arrays so the loop over samples for one
light has no branches and vectorises."""


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _light_factors(px, py, pz, nx, ny, nz, vx, vy, vz, sigma,
                   positional, lx, ly, lz, sx, sy, sz, cos_cutoff, tau, k_c, k_l, k_q, has_spot, blinn):
    """The geometric factors of one light at one sample, as the slides write them.

    Returns (att·spot, att·spot·(n·d), att·spot·f·(r·v)^σ, denominator ≤ 0). A directional light comes with
    ``positional`` = 0, l the unit vector towards it and (k_c, k_l, k_q) = (1, 0, 0), so one arithmetic
    serves both; written with selects only, so that a loop over samples vectorises.
    """
    zero = like(px, 0)
    one = like(px, 1)
    # d: unit vector from p to the light; ‖p − l‖ and the attenuation 1/(k_c + k_l‖p−l‖ + k_q‖p−l‖²)
    dx, dy, dz = lx - positional * px, ly - positional * py, lz - positional * pz
    dist = np.sqrt(dx * dx + dy * dy + dz * dz)
    denominator = k_c + (k_l + k_q * dist) * dist
    att = select(denominator > zero, one / denominator, zero)
    inv = select(dist > zero, one / dist, zero)
    dx, dy, dz = dx * inv, dy * inv, dz * inv
    # spot: (s·(p−l)/‖p−l‖)^τ = (−s·d)^τ inside the cone (cos ≥ cos δ), 0 outside
    cosine = -(sx * dx + sy * dy + sz * dz)
    inside = (cosine >= cos_cutoff) & (dist > zero)
    spot = select(has_spot, select(inside, power(max(cosine, zero), tau), zero), one)
    scale = att * spot
    # light behind the surface (n·d ≤ 0): no diffuse, no specular
    n_dot_d = nx * dx + ny * dy + nz * dz
    lit = n_dot_d > zero
    # Blinn: n·ĥ with h = d + v; Phong: r·v with r = 2(n·d)n − d
    hx, hy, hz = dx + vx, dy + vy, dz + vz
    h_length = np.sqrt(hx * hx + hy * hy + hz * hz)
    n_dot_h = (nx * hx + ny * hy + nz * hz) * select(h_length > zero, one / h_length, zero)
    twice = n_dot_d + n_dot_d
    r_dot_v = (twice * nx - dx) * vx + (twice * ny - dy) * vy + (twice * nz - dz) * vz
    specular = power(max(select(blinn, n_dot_h, r_dot_v), zero), sigma)
    diffuse = select(lit, scale * n_dot_d, zero)
    specular = select(lit, scale * specular, zero)
    return scale, diffuse, specular, denominator <= zero


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _clamp01(x):
    return min(max(x, like(x, 0)), like(x, 1))


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _load_block(start, count, points, normals, material_ids, front_facing, eye, view, shininess,
                n_front, local_viewer, two_sided, p, nrm, v, sigma, mat):
    """Copy samples [start, start + count) into per-component rows: positions, unit (and for back faces
    flipped) normals, the unit vector to the viewer, material row and σ. A sample that is not finite or has a
    zero normal is shaded black and counted. Returns (bad inputs, zero normals)."""
    bad_input = 0
    zero_normal = 0
    zero = like(eye[0], 0)
    one = like(eye[0], 1)
    for j in range(count):  # branch-free, so that it vectorises: every array is read at every i
        i = start + j
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        finite = (np.isfinite(px) & np.isfinite(py) & np.isfinite(pz)
                  & np.isfinite(nx) & np.isfinite(ny) & np.isfinite(nz))
        length = np.sqrt(nx * nx + ny * ny + nz * nz)
        back = two_sided & (not front_facing[i])
        usable = finite & (length != zero)
        bad_input += not finite
        zero_normal += finite & (length == zero)
        scale = select(usable, select(back, -one, one) / length, zero)  # GL_NORMALIZE, −n on back faces
        px, py, pz = select(usable, px, zero), select(usable, py, zero), select(usable, pz, zero)
        p[0, j], p[1, j], p[2, j] = px, py, pz
        nrm[0, j], nrm[1, j], nrm[2, j] = nx * scale, ny * scale, nz * scale
        ex, ey, ez = eye[0] - px, eye[1] - py, eye[2] - pz
        to_eye = np.sqrt(ex * ex + ey * ey + ez * ez)
        inverse = select(to_eye > zero, one / to_eye, zero)
        v[0, j] = select(local_viewer, ex * inverse, view[0])
        v[1, j] = select(local_viewer, ey * inverse, view[1])
        v[2, j] = select(local_viewer, ez * inverse, view[2])
        m = material_ids[i] + select(back, n_front, material_ids.dtype.type(0))
        mat[j] = m
        sigma[j] = shininess[m]
    return bad_input, zero_normal


@numba.njit(parallel=True, cache=True, fastmath=_FASTMATH, error_model="numpy")
def _shade_kernel(points, normals, material_ids, front_facing, lights, w_ambient, w_diffuse, w_specular,
                  emission, global_ambient, shininess, eye, view, flags, out, aovs):
    """Shade (n, 3) samples into ``out`` (and the (4, n, 3) ``aovs``); returns the three problem counters."""
    n_samples = points.shape[0]
    n_lights = lights.shape[0]
    n_front = material_ids.dtype.type(w_ambient.shape[0] // 2)
    blinn = flags[_BLINN] != 0
    local_viewer = flags[_LOCAL_VIEWER] != 0
    two_sided = flags[_TWO_SIDED] != 0
    separate = flags[_SEPARATE] != 0
    clamp = flags[_CLAMP] != 0
    write_aovs = flags[_WRITE_AOVS] != 0
    n_blocks = (n_samples + _BLOCK - 1) // _BLOCK
    counters = np.zeros((n_blocks, 3), dtype=np.int64)
    dtype = out.dtype
    for b in numba.prange(n_blocks):
        start = b * _BLOCK
        count = min(_BLOCK, n_samples - start)
        p = np.empty((3, _BLOCK), dtype)
        nrm = np.empty((3, _BLOCK), dtype)
        v = np.empty((3, _BLOCK), dtype)
        sigma = np.empty(_BLOCK, dtype)
        mat = np.empty(_BLOCK, np.int32)
        g_a = np.empty(_BLOCK, dtype)
        g_d = np.empty(_BLOCK, dtype)
        g_s = np.empty(_BLOCK, dtype)
        ambient = np.zeros((3, _BLOCK), dtype)
        diffuse = np.zeros((3, _BLOCK), dtype)
        specular = np.zeros((3, _BLOCK), dtype)
        bad_input, zero_normal = _load_block(start, count, points, normals, material_ids, front_facing,
                                             eye, view, shininess, n_front, local_viewer, two_sided,
                                             p, nrm, v, sigma, mat)
        uniform = True
        for j in range(count):
            uniform = uniform and mat[j] == mat[0]
        zero_attenuation = 0
        for k in range(n_lights):
            light = lights[k]
            positional, lx, ly, lz = light[_POSITIONAL], light[_X], light[_Y], light[_Z]
            sx, sy, sz, cos_cutoff, tau = light[_SX], light[_SY], light[_SZ], light[_COS_CUTOFF], light[_EXPONENT]
            k_c, k_l, k_q = light[_KC], light[_KL], light[_KQ]
            has_spot = light[_HAS_SPOT] != 0
            for j in range(count):
                g_a[j], g_d[j], g_s[j], bad = _light_factors(
                    p[0, j], p[1, j], p[2, j], nrm[0, j], nrm[1, j], nrm[2, j], v[0, j], v[1, j], v[2, j],
                    sigma[j], positional, lx, ly, lz, sx, sy, sz, cos_cutoff, tau, k_c, k_l, k_q,
                    has_spot, blinn)
                zero_attenuation += bad
            if uniform:
                m = mat[0]
                for c in range(3):
                    wa, wd, ws = w_ambient[m, k, c], w_diffuse[m, k, c], w_specular[m, k, c]
                    for j in range(count):
                        ambient[c, j] += g_a[j] * wa
                        diffuse[c, j] += g_d[j] * wd
                        specular[c, j] += g_s[j] * ws
            else:
                for c in range(3):
                    for j in range(count):
                        ambient[c, j] += g_a[j] * w_ambient[mat[j], k, c]
                        diffuse[c, j] += g_d[j] * w_diffuse[mat[j], k, c]
                        specular[c, j] += g_s[j] * w_specular[mat[j], k, c]
        for j in range(count):
            i = start + j
            m = mat[j]
            for c in range(3):
                e = emission[m, c]
                a = ambient[c, j] + global_ambient[m, c]
                primary = e + a + diffuse[c, j]
                if clamp and separate:
                    out[i, c] = _clamp01(_clamp01(primary) + _clamp01(specular[c, j]))
                elif clamp:
                    out[i, c] = _clamp01(primary + specular[c, j])
                else:
                    out[i, c] = primary + specular[c, j]
                if write_aovs:
                    aovs[0, i, c] = e
                    aovs[1, i, c] = a
                    aovs[2, i, c] = diffuse[c, j]
                    aovs[3, i, c] = specular[c, j]
        counters[b, _BAD_INPUT] = bad_input
        counters[b, _ZERO_NORMAL] = zero_normal
        counters[b, _ZERO_ATTENUATION] = zero_attenuation
    return counters.sum(axis=0)


def _as_samples(array: object, name: str) -> np.ndarray:
    """Check a (..., 3) float32/float64 array of samples; returns it as an ndarray."""
    if not isinstance(array, np.ndarray):
        try:
            array = np.asarray(array, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"{name}: expected an array of shape (..., 3), got {array!r}") from None
    if array.dtype not in (np.float32, np.float64):
        raise TypeError(f"{name}: dtype must be float32 or float64, got {array.dtype}")
    if array.ndim == 0 or array.shape[-1] != 3:
        raise ValueError(f"{name}: shape must be (..., 3), got {array.shape}")
    return array


def _materials_table(material, back_material, material_ids, leading: tuple[int, ...]):
    """Front materials followed by their back materials, and the (n,) int32 ids into the front ones."""
    single = isinstance(material, Material)
    front = [material] if single else list(material)
    for index, m in enumerate(front):
        if not isinstance(m, Material):
            raise TypeError(f"material[{index}]: expected a Material, got {m!r}")
    if not front:
        raise ValueError("material: the material sequence is empty")
    if back_material is None:
        back = front
    elif isinstance(back_material, Material):
        back = [back_material] * len(front)
    else:
        back = list(back_material)
        if len(back) != len(front) or not all(isinstance(m, Material) for m in back):
            raise ValueError(f"back_material: expected a Material or {len(front)} Materials, got {back_material!r}")
    n = int(np.prod(leading, dtype=np.int64))
    if material_ids is None:
        if not single and len(front) > 1:
            raise ValueError("material_ids: required when several materials are given")
        ids = np.zeros(n, dtype=np.int32)
    else:
        ids = np.asarray(material_ids)
        if ids.shape != leading:
            raise ValueError(f"material_ids: shape must be {leading}, got {ids.shape}")
        if not np.issubdtype(ids.dtype, np.integer):
            raise TypeError(f"material_ids: dtype must be an integer type, got {ids.dtype}")
        if ids.size and (ids.min() < 0 or ids.max() >= len(front)):
            bad = ids[(ids < 0) | (ids >= len(front))].flat[0]
            raise ValueError(f"material_ids: must be in [0, {len(front) - 1}], got {bad}")
        ids = np.ascontiguousarray(ids.reshape(n), dtype=np.int32)
    return front + back, ids


def _check_gl_limits(materials: Sequence[Material], lights: Sequence[object]) -> None:
    for m in materials:
        if m.shininess > GL_SHININESS_MAX:
            raise ValueError(f"material.shininess: must be in [0, 128] for OpenGL (GL_INVALID_VALUE), got {m.shininess!r}")
    for index, light in enumerate(lights):
        if isinstance(light, SpotLight) and light.exponent > GL_SPOT_EXPONENT_MAX:
            raise ValueError(f"lights[{index}].exponent: must be in [0, 128] for OpenGL (GL_INVALID_VALUE), got {light.exponent!r}")


def _raise_for_counters(counters, points, normals) -> None:
    bad_input, zero_normal, zero_attenuation = counters
    if bad_input:
        for name, array in (("points", points), ("normals", normals)):
            bad = ~np.isfinite(array).all(axis=-1)
            if bad.any():
                index = np.argwhere(bad)[0]
                raise ValueError(f"{name}: {int(bad.sum())} samples are NaN or infinite, first at {tuple(int(i) for i in index)}: {array[tuple(index)]}")
    if zero_normal:
        index = np.argwhere(np.all(normals == 0, axis=-1))[0]
        raise ValueError(f"normals: {zero_normal} normals have zero length, first at {tuple(int(i) for i in index)}")
    if zero_attenuation:
        raise ValueError(
            f"lights: attenuation k_c + k_l d + k_q d^2 is zero at {zero_attenuation} sample-light pairs "
            "(a sample at the position of a light with k_c = 0)"
        )


def shade(
    points,
    normals,
    lights: Sequence[object],
    material: Material | Sequence[Material],
    model: LightModel | None = None,
    eye=(0.0, 0.0, 0.0),
    view_direction=(0.0, 0.0, 1.0),
    back_material: Material | Sequence[Material] | None = None,
    aovs: bool = False,
    material_ids=None,
    front_facing=None,
    weights: ShadingWeights | None = None,
):
    """Evaluate the Phong model at surface samples.

    Parameters
    ----------
    points
        (..., 3) float32 or float64 sample positions p, in the lights' frame (world units).
    normals
        (..., 3) surface normals n, same shape; any non-zero length (normalised inside, as ``GL_NORMALIZE``).
    lights
        Any number of `AmbientLight`, `DirectionalLight`, `PointLight`, `SpotLight`.
    material
        A `Material`, or a sequence of them indexed by ``material_ids``.
    model
        The `LightModel`; default ``LightModel.slides()``.
    eye
        Viewer position (world units), used when ``model.local_viewer``.
    view_direction
        Unit vector from the surface towards an infinite viewer, used when not ``model.local_viewer``
        (OpenGL's (0, 0, 1) in eye coordinates).
    back_material
        Material(s) for back-facing samples when ``model.two_sided``; default: the front material.
    aovs
        Also return the per-term buffers.
    material_ids
        (...) integer array of indices into ``material``, required with several materials.
    front_facing
        (...) bool array; with ``model.two_sided`` the samples where it is False use the back material and
        −n. Default: front-facing where n points towards the viewer (n·v ≥ 0).
    weights
        Pre-computed per-term weights (spectral mode); default: the RGB products of ``material`` and
        ``lights``.

    Returns
    -------
    radiance : ndarray
        (..., 3) linear radiance in the dtype of ``points`` (clamped to [0, 1] when ``model.clamp`` is
        ``"final"``).
    aov : dict of str to ndarray, only with ``aovs=True``
        ``"emission"``, ``"ambient"``, ``"diffuse"``, ``"specular"``: (..., 3) unclamped terms that sum to
        the unclamped radiance.

    Raises
    ------
    TypeError, ValueError
        For wrong shapes or dtypes, NaN or infinite samples, zero-length normals, a sample where a light's
        attenuation is zero, or (``model.gl_limits``) GL parameters out of range. No output then.
    """
    model = LightModel.slides() if model is None else model
    if not isinstance(model, LightModel):
        raise TypeError(f"model: expected a LightModel, got {model!r}")
    points = _as_samples(points, "points")
    normals = _as_samples(normals, "normals")
    if points.shape != normals.shape:
        raise ValueError(f"normals: shape must equal points' {points.shape}, got {normals.shape}")
    dtype = np.result_type(points.dtype, normals.dtype)
    leading = points.shape[:-1]
    n = int(np.prod(leading, dtype=np.int64))
    materials, ids = _materials_table(material, back_material, material_ids, leading)
    eye_array = np.array(as_triple(eye, "eye"), dtype=dtype)
    view_array = np.array(as_direction(view_direction, "view_direction"), dtype=dtype)
    table, shaded, ambient = pack_lights(list(lights), dtype)
    if model.gl_limits:
        _check_gl_limits(materials, list(lights))
    weights = rgb_weights(materials, shaded, ambient, model) if weights is None else weights
    flat_points = np.ascontiguousarray(points.reshape(n, 3), dtype=dtype)
    flat_normals = np.ascontiguousarray(normals.reshape(n, 3), dtype=dtype)
    facing = _front_facing(front_facing, flat_points, flat_normals, eye_array, view_array, model, leading)
    flags = np.array([model.specular == "blinn", model.local_viewer, model.two_sided,
                      model.separate_specular, model.clamp == "final", aovs], dtype=np.int64)
    out = np.empty((n, 3), dtype=dtype)
    aov_buffer = np.empty((4, n, 3) if aovs else (4, 1, 3), dtype=dtype)
    cast = lambda a: np.ascontiguousarray(a, dtype=dtype)  # noqa: E731
    counters = _shade_kernel(
        flat_points, flat_normals, ids, facing, table,
        cast(weights.ambient), cast(weights.diffuse), cast(weights.specular),
        cast(weights.emission), cast(weights.global_ambient), cast(weights.shininess),
        eye_array, view_array, flags, out, aov_buffer,
    )
    _raise_for_counters(counters, points, normals)
    radiance = out.reshape(leading + (3,))
    if not aovs:
        return radiance
    return radiance, {name: aov_buffer[k].reshape(leading + (3,)) for k, name in enumerate(AOV_NAMES)}


def _front_facing(front_facing, points, normals, eye, view, model: LightModel, leading) -> np.ndarray:
    """(n,) bool: which samples are front-facing (all of them unless the lighting is two-sided). Always n
    long: the kernel reads every entry."""
    n = points.shape[0]
    if not model.two_sided:
        return np.ones(n, dtype=np.bool_)
    if front_facing is not None:
        facing = np.asarray(front_facing)
        if facing.shape != leading or facing.dtype != np.bool_:
            raise ValueError(f"front_facing: expected a bool array of shape {leading}, got {facing.dtype} {facing.shape}")
        return np.ascontiguousarray(facing.reshape(n))
    towards_viewer = (eye - points) if model.local_viewer else view
    return np.einsum("ij,ij->i", normals, np.broadcast_to(towards_viewer, normals.shape)) >= 0
