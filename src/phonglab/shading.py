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

from ._validate import as_direction, as_triple
from .lights import GL_SPOT_EXPONENT_MAX, AmbientLight, DirectionalLight, PointLight, SpotLight
from .materials import GL_SHININESS_MAX, Material
from .model import LightModel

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
        row = np.zeros(_LIGHT_COLUMNS)
        if isinstance(light, AmbientLight):
            ambient.append(light)
            continue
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


@numba.njit(inline="always", fastmath=_FASTMATH)
def _light_factors(px, py, pz, nx, ny, nz, vx, vy, vz, light, sigma, blinn):
    """The geometric factors of one light at one sample: (att·spot, att·spot·(n·d), att·spot·f·(r·v)^σ, ok).

    ``ok`` is False where the attenuation denominator k_c + k_l‖p−l‖ + k_q‖p−l‖² is not positive.
    """
    dx, dy, dz = light[_X], light[_Y], light[_Z]
    att = 1.0
    spot = 1.0
    ok = True
    if light[_POSITIONAL] != 0.0:
        dx, dy, dz = dx - px, dy - py, dz - pz
        dist = np.sqrt(dx * dx + dy * dy + dz * dz)
        denominator = light[_KC] + light[_KL] * dist + light[_KQ] * dist * dist
        if denominator > 0.0:
            att = 1.0 / denominator
        else:
            att = 0.0
            ok = False
        if dist > 0.0:
            dx, dy, dz = dx / dist, dy / dist, dz / dist
        if light[_HAS_SPOT] != 0.0:
            # s·(p−l)/‖p−l‖ = −s·d
            cosine = -(light[_SX] * dx + light[_SY] * dy + light[_SZ] * dz)
            if cosine < light[_COS_CUTOFF] or dist == 0.0:
                spot = 0.0
            else:
                spot = max(cosine, 0.0) ** light[_EXPONENT]
    scale = att * spot
    n_dot_d = nx * dx + ny * dy + nz * dz
    if n_dot_d <= 0.0:
        return scale, 0.0, 0.0, ok
    if blinn:
        hx, hy, hz = dx + vx, dy + vy, dz + vz
        h_length = np.sqrt(hx * hx + hy * hy + hz * hz)
        cosine = (nx * hx + ny * hy + nz * hz) / h_length if h_length > 0.0 else 0.0
    else:
        # r = 2(n·d)n − d
        rx = 2.0 * n_dot_d * nx - dx
        ry = 2.0 * n_dot_d * ny - dy
        rz = 2.0 * n_dot_d * nz - dz
        cosine = rx * vx + ry * vy + rz * vz
    specular = max(cosine, 0.0) ** sigma
    return scale, scale * n_dot_d, scale * specular, ok


@numba.njit(inline="always", fastmath=_FASTMATH)
def _clamp01(x):
    return min(max(x, 0.0), 1.0)


@numba.njit(parallel=True, cache=True, fastmath=_FASTMATH)
def _shade_kernel(points, normals, material_ids, front_facing, lights, w_ambient, w_diffuse, w_specular,
                  emission, global_ambient, shininess, eye, view, flags, out, aovs):
    n_samples = points.shape[0]
    n_lights = lights.shape[0]
    n_front = material_ids.dtype.type(w_ambient.shape[0] // 2)
    blinn = flags[_BLINN] != 0
    local_viewer = flags[_LOCAL_VIEWER] != 0
    two_sided = flags[_TWO_SIDED] != 0
    separate = flags[_SEPARATE] != 0
    clamp = flags[_CLAMP] != 0
    write_aovs = flags[_WRITE_AOVS] != 0
    bad_input = 0
    zero_normal = 0
    zero_attenuation = 0
    for i in numba.prange(n_samples):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        for c in range(3):
            out[i, c] = 0.0
        if not (np.isfinite(px) and np.isfinite(py) and np.isfinite(pz)
                and np.isfinite(nx) and np.isfinite(ny) and np.isfinite(nz)):
            bad_input += 1
            continue
        n_length = np.sqrt(nx * nx + ny * ny + nz * nz)
        if n_length == 0.0:
            zero_normal += 1
            continue
        nx, ny, nz = nx / n_length, ny / n_length, nz / n_length  # GL_NORMALIZE
        m = material_ids[i]
        if two_sided and not front_facing[i]:
            nx, ny, nz = -nx, -ny, -nz
            m += n_front
        if local_viewer:
            vx, vy, vz = eye[0] - px, eye[1] - py, eye[2] - pz
            v_length = np.sqrt(vx * vx + vy * vy + vz * vz)
            if v_length > 0.0:
                vx, vy, vz = vx / v_length, vy / v_length, vz / v_length
        else:
            vx, vy, vz = view[0], view[1], view[2]
        sigma = shininess[m]
        a0 = global_ambient[m, 0]
        a1 = global_ambient[m, 1]
        a2 = global_ambient[m, 2]
        d0 = d1 = d2 = s0 = s1 = s2 = 0.0
        for k in range(n_lights):
            g_a, g_d, g_s, ok = _light_factors(px, py, pz, nx, ny, nz, vx, vy, vz, lights[k], sigma, blinn)
            if not ok:
                zero_attenuation += 1
            a0 += g_a * w_ambient[m, k, 0]
            a1 += g_a * w_ambient[m, k, 1]
            a2 += g_a * w_ambient[m, k, 2]
            d0 += g_d * w_diffuse[m, k, 0]
            d1 += g_d * w_diffuse[m, k, 1]
            d2 += g_d * w_diffuse[m, k, 2]
            s0 += g_s * w_specular[m, k, 0]
            s1 += g_s * w_specular[m, k, 1]
            s2 += g_s * w_specular[m, k, 2]
        e0, e1, e2 = emission[m, 0], emission[m, 1], emission[m, 2]
        p0, p1, p2 = e0 + a0 + d0, e1 + a1 + d1, e2 + a2 + d2
        if clamp and separate:
            out[i, 0] = _clamp01(_clamp01(p0) + _clamp01(s0))
            out[i, 1] = _clamp01(_clamp01(p1) + _clamp01(s1))
            out[i, 2] = _clamp01(_clamp01(p2) + _clamp01(s2))
        elif clamp:
            out[i, 0] = _clamp01(p0 + s0)
            out[i, 1] = _clamp01(p1 + s1)
            out[i, 2] = _clamp01(p2 + s2)
        else:
            out[i, 0] = p0 + s0
            out[i, 1] = p1 + s1
            out[i, 2] = p2 + s2
        if write_aovs:
            aovs[0, i, 0], aovs[0, i, 1], aovs[0, i, 2] = e0, e1, e2
            aovs[1, i, 0], aovs[1, i, 1], aovs[1, i, 2] = a0, a1, a2
            aovs[2, i, 0], aovs[2, i, 1], aovs[2, i, 2] = d0, d1, d2
            aovs[3, i, 0], aovs[3, i, 1], aovs[3, i, 2] = s0, s1, s2
    return bad_input, zero_normal, zero_attenuation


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
    for index, m in enumerate(materials):
        if m.shininess > GL_SHININESS_MAX:
            raise ValueError(f"material.shininess: must be in [0, 128] for OpenGL (GL_INVALID_VALUE), got {m.shininess!r}")
    for index, light in enumerate(lights):
        if isinstance(light, SpotLight) and light.exponent > GL_SPOT_EXPONENT_MAX:
            raise ValueError(f"lights[{index}].exponent: must be in [0, 128] for OpenGL (GL_INVALID_VALUE), got {light.exponent!r}")


def _raise_for_counters(counters, points, normals, lights) -> None:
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
    _raise_for_counters(counters, points, normals, lights)
    radiance = out.reshape(leading + (3,))
    if not aovs:
        return radiance
    return radiance, {name: aov_buffer[k].reshape(leading + (3,)) for k, name in enumerate(AOV_NAMES)}


def _front_facing(front_facing, points, normals, eye, view, model: LightModel, leading) -> np.ndarray:
    """(n,) bool: which samples are front-facing (only needed for two-sided lighting)."""
    n = points.shape[0]
    if not model.two_sided:
        return np.ones(1, dtype=np.bool_)  # not read by the kernel
    if front_facing is not None:
        facing = np.asarray(front_facing)
        if facing.shape != leading or facing.dtype != np.bool_:
            raise ValueError(f"front_facing: expected a bool array of shape {leading}, got {facing.dtype} {facing.shape}")
        return np.ascontiguousarray(facing.reshape(n))
    towards_viewer = (eye - points) if model.local_viewer else view
    return np.einsum("ij,ij->i", normals, np.broadcast_to(towards_viewer, normals.shape)) >= 0
