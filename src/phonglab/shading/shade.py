"""`shade`: the Phong model evaluated at arbitrary surface samples, arrays in and arrays out.

This is the public entry to the compiled kernel (`phonglab.shading.kernel`, where the model's formula is
written out): it checks and flattens the inputs, packs the lights and the per-term weights
(`phonglab.shading.weights`), checks that every value fits the samples' dtype, calls the kernel once and
turns its counters into errors. The samples themselves are checked by the kernel as it reads them (one pass
over memory instead of several): where it counts a refused sample or a non-finite result, this module finds
and names the first one, so that the error path alone pays for the masks. The kernel (and numba) is
imported on the first call, so importing this module stays light.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence

import numpy as np
import numpy.typing as npt

from .._validate import as_direction, as_flag, as_triple
from ..errors import InputError
from ..model.light_model import LightModel
from ..model.lights import AmbientLight
from ..model.materials import Material
from .weights import (
    AOV_NAMES,
    COS_CUTOFF,
    EXPONENT,
    KC,
    KQ,
    POSITIONAL,
    SX,
    SZ,
    WEIGHT_NAMES,
    ShadingWeights,
    X,
    Z,
    checked_weights,
    coordinate_limit,
    first_non_finite,
    in_dtype,
    pack_lights,
    rgb_weights,
)

__all__ = ["shade"]


def _as_samples(array: object, name: str) -> np.ndarray:
    """Return a (..., 3) float32 or float64 array of samples as an ndarray; other dtypes raise TypeError."""
    if not isinstance(array, np.ndarray):
        try:
            array = np.asarray(array, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"{name}: expected an array of shape (..., 3), got {array!r}") from None
    if array.dtype not in (np.float32, np.float64):
        raise TypeError(f"{name}: dtype must be float32 or float64, got {array.dtype}")
    if array.ndim == 0 or array.shape[-1] != 3:
        raise InputError("shape must be (..., 3)", key=name, value=array.shape)
    return array


def _as_list(value: object, name: str, what: str) -> list[object]:
    """``value`` (a sequence of ``what``) as a list; a string or a non-iterable raises TypeError."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise TypeError(f"{name}: expected a sequence of {what}, got {value!r}")
    return list(value)


def _as_array(value: object, name: str) -> np.ndarray:
    """``value`` as an ndarray; what numpy cannot convert (a ragged list) raises `InputError` keyed ``name``."""
    try:
        return np.asarray(value)
    except (TypeError, ValueError):
        raise InputError("expected an array", key=name, value=value) from None


def _front_and_back(
    material: Material | Sequence[Material], back_material: Material | Sequence[Material] | None
) -> tuple[list[Material], list[Material]]:
    """The front materials and as many back materials (the front ones where none are given)."""
    given = [material] if isinstance(material, Material) else _as_list(material, "material", "Materials")
    front: list[Material] = []
    for index, m in enumerate(given):
        if not isinstance(m, Material):
            raise TypeError(f"material[{index}]: expected a Material, got {m!r}")
        front.append(m)
    if not front:
        raise InputError("the material sequence is empty", key="material")
    if back_material is None:
        return front, front
    if isinstance(back_material, Material):
        return front, [back_material] * len(front)
    given = _as_list(back_material, "back_material", "Materials")
    back = [m for m in given if isinstance(m, Material)]
    if not len(back) == len(given) == len(front):
        raise InputError(f"expected a Material or {len(front)} Materials", key="back_material", value=back_material)
    return front, back


@functools.lru_cache(maxsize=4)
def _filled(n: int, dtype: type[np.generic], value: int) -> np.ndarray:
    """A shared (n,) array of ``value`` that nothing writes, made once per size (rendering shades bands of one size).

    The kernel's material rows or front-facing flags where every sample has the same. A fresh one per call would
    cost its allocation and then page faults in the kernel (about 1 ms at 1080p, worse on two threads). Zeros come
    from ``np.zeros``: pages never written all map the system's one page of zeros, which stays in the cache.
    """
    return np.zeros(n, dtype=dtype) if value == 0 else np.full(n, value, dtype=dtype)


def _material_rows(material_ids: object, count: int, leading: tuple[int, ...]) -> np.ndarray:
    """(n,) int32 indices into the ``count`` front materials, from an integer array of shape ``leading``."""
    n = int(np.prod(leading, dtype=np.int64))
    if material_ids is None:
        if count > 1:
            raise InputError("required when several materials are given", key="material_ids")
        return _filled(n, np.int32, 0)
    ids = _as_array(material_ids, "material_ids")
    if ids.shape != leading:
        raise InputError(f"shape must be {leading}", key="material_ids", value=ids.shape)
    if not np.issubdtype(ids.dtype, np.integer):
        raise TypeError(f"material_ids: dtype must be an integer type, got {ids.dtype}")
    if ids.size and (ids.min() < 0 or ids.max() >= count):
        bad = ids[(ids < 0) | (ids >= count)].flat[0]
        raise InputError(f"must be in [0, {count - 1}]", key="material_ids", value=int(bad))
    return np.ascontiguousarray(ids.reshape(n), dtype=np.int32)


def _first(bad: npt.NDArray[np.bool_], leading: tuple[int, ...]) -> tuple[int, tuple[int, ...]]:
    """The flat position of the first True in the (n,) mask ``bad`` and that sample's index in ``leading``."""
    flat = int(np.argmax(bad))
    return flat, tuple(int(i) for i in np.unravel_index(flat, leading))


def _sample_error(array: np.ndarray, name: str, bad: npt.NDArray[np.bool_], reason: str,
                  leading: tuple[int, ...]) -> InputError:
    """The `InputError` for the samples of the (n, 3) ``array`` where ``bad``, naming the first of them."""
    flat, index = _first(bad, leading)
    return InputError(f"{int(bad.sum())} {reason}, first at {index}", key=name, value=array[flat])


def _check_samples(points: np.ndarray, normals: np.ndarray, leading: tuple[int, ...]) -> None:
    """Raise `InputError` naming the first sample that cannot be shaded in the arrays' dtype, if any.

    Points must be finite and within ±`coordinate_limit`; normals finite with a squared length that is a
    normal number of the dtype (so that ``GL_NORMALIZE`` neither underflows to zero nor overflows). Called
    where the kernel, which checks the same conditions, refused samples: one reduction per array, and the
    masks only for the array at fault.
    """
    limit = coordinate_limit(points.dtype)
    if points.size and not (points.max() <= limit and points.min() >= -limit):  # False for NaN too
        finite = np.isfinite(points).all(axis=-1)
        if not finite.all():
            raise _sample_error(points, "points", ~finite, "samples are NaN or infinite", leading)
        raise _sample_error(points, "points", ~(np.abs(points) <= limit).all(axis=-1),
                            f"samples lie beyond ±{limit:.3g}, where squared distances overflow {points.dtype}",
                            leading)
    info = np.finfo(normals.dtype)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        x, y, z = normals[:, 0], normals[:, 1], normals[:, 2]
        squared = x * x + y * y + z * z  # half the time of einsum on strided float32 columns
    if squared.size and not (squared.min() >= info.tiny and squared.max() <= info.max):
        finite = np.isfinite(normals).all(axis=-1)
        if not finite.all():
            raise _sample_error(normals, "normals", ~finite, "samples are NaN or infinite", leading)
        zero = np.logical_not(normals.any(axis=-1))
        if zero.any():
            raise _sample_error(normals, "normals", zero, "normals have zero length", leading)
        raise _sample_error(normals, "normals", ~((squared >= info.tiny) & (squared <= info.max)),
                            f"normals are too short or too long to normalise in {normals.dtype} (squared "
                            f"length outside [{info.tiny:.3g}, {info.max:.3g}])", leading)


_TABLE_FIELDS = {X: "position", X + 1: "position", Z: "position", SX: "direction", SX + 1: "direction",
                 SZ: "direction", COS_CUTOFF: "cutoff", EXPONENT: "exponent", KC: "attenuation",
                 KC + 1: "attenuation", KQ: "attenuation"}
"""The light parameter each column of the packed light table comes from."""


def _checked_table(table: np.ndarray, light_keys: Sequence[str], dtype: np.dtype) -> np.ndarray:
    """The float64 light table in ``dtype``, after checking that every entry fits it.

    Raises `InputError` keyed by the light's parameter for a position beyond ±`coordinate_limit` or a
    value that overflows ``dtype`` (an attenuation or spot exponent beyond float32 range).
    """
    limit = coordinate_limit(dtype)
    far = (table[:, POSITIONAL] != 0) & ~(np.abs(table[:, X : Z + 1]) <= limit).all(axis=1)
    if far.any():
        k = int(np.argmax(far))
        raise InputError(f"must be within ±{limit:.3g} for {dtype} samples (squared distances overflow)",
                         key=f"{light_keys[k]}.position", value=tuple(float(c) for c in table[k, X : Z + 1]))
    with np.errstate(over="ignore"):
        cast = np.ascontiguousarray(table, dtype=dtype)
    if not np.isfinite(cast).all():
        k, column = (int(i) for i in np.argwhere(~np.isfinite(cast))[0])
        raise InputError(f"overflows {dtype}", key=f"{light_keys[k]}.{_TABLE_FIELDS[column]}",
                         value=float(table[k, column]))
    return cast


def _material_key(row: int, n_front: int, material: object, back_material: object) -> str:
    """The key of the material behind weight row ``row`` (front materials, then back ones)."""
    if row >= n_front and back_material is not None:
        name, value, index = "back_material", back_material, row - n_front
    else:
        name, value, index = "material", material, row % n_front
    return name if isinstance(value, Material) else f"{name}[{index}]"


def _rgb_weight_error(name: str, index: tuple[int, ...], materials: Sequence[Material],
                      lights: Sequence[object], keys: tuple[Sequence[str], Sequence[str]],
                      dtype: np.dtype) -> InputError:
    """The `InputError` for an RGB weight (a material value times a light's) that overflows ``dtype``."""
    material_keys, light_keys = keys
    term = "ambient" if name == "global_ambient" else name
    own = getattr(materials[index[0]], term)
    if name == "global_ambient":
        return InputError(f"times the global ambient (model and ambient lights) overflows {dtype}",
                          key=f"{material_keys[index[0]]}.{term}", value=own)
    if name not in ("ambient", "diffuse", "specular"):
        return InputError(f"overflows {dtype}", key=f"{material_keys[index[0]]}.{term}", value=own)
    other = getattr(lights[index[1]], term)
    pair = [(f"{material_keys[index[0]]}.{term}", own), (f"{light_keys[index[1]]}.{term}", other)]
    pair.sort(key=lambda entry: -max(abs(c) for c in entry[1]))  # name the larger of the two factors
    (key, value), (partner, _) = pair
    return InputError(f"times {partner} overflows {dtype}", key=key, value=value)


def _kernel_weights(weights: object, materials: Sequence[Material], shaded: Sequence[object],
                    ambient: Sequence[AmbientLight], model: LightModel, keys: tuple[Sequence[str], Sequence[str]],
                    dtype: np.dtype) -> dict[str, np.ndarray]:
    """The `WEIGHT_NAMES` arrays in ``dtype``: the given ``weights`` checked, or the RGB products.

    Raises `InputError` for a weight that is not finite in ``dtype``: keyed ``weights.<field>[index]`` for
    given weights, by the material or light parameter for RGB ones; TypeError for ``weights`` of another type.
    """
    if weights is None:
        products = rgb_weights(materials, shaded, ambient, model)
        arrays = {name: getattr(products, name) for name in WEIGHT_NAMES}
    else:
        arrays = checked_weights(weights, len(materials), len(shaded))
    cast = in_dtype(arrays, dtype)
    bad = first_non_finite(cast)
    if bad is None:
        return cast
    name, index = bad
    if weights is None:
        raise _rgb_weight_error(name, index, materials, shaded, keys, dtype)
    raise InputError(f"must be finite and within {dtype} range", key=f"weights.{name}[{', '.join(map(str, index))}]",
                     value=float(arrays[name][index]))


_Samples = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(n, 3) points, (n, 3) normals, (n,) material rows, (n,) front-facing, (3,) eye, (3,) view direction."""


def _run_kernel(samples: _Samples, table: np.ndarray, w: dict[str, np.ndarray],
                flags: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Call the kernel; return its (n, 3) radiance, its (4, n, 3) or (4, 1, 3) AOV buffer and its counters."""
    from .kernel import FLAGS, shade_kernel  # numba loads here, on first use

    points, normals, ids, facing, eye, view = samples
    n = points.shape[0]
    out = np.empty((n, 3), dtype=points.dtype)
    aov_buffer = np.empty((4, n, 3) if flags[FLAGS.index("write_aovs")] else (4, 1, 3), dtype=points.dtype)
    counters = shade_kernel(points, normals, ids, facing, table, w["ambient"], w["diffuse"], w["specular"],
                            w["emission"], w["global_ambient"], w["shininess"], eye, view, flags, out, aov_buffer)
    return out, aov_buffer, counters


def _overflow_error(samples: _Samples, table: np.ndarray, w: dict[str, np.ndarray], flags: np.ndarray,
                    light_keys: Sequence[str], leading: tuple[int, ...]) -> InputError:
    """The `InputError` for a radiance that overflowed: the first such sample, shaded again light by light.

    Finite inputs overflow when an attenuation 1/(k_c + k_l d + k_q d²) is huge (a sample next to a light
    with a tiny k_c) or when large intensities and reflectances add up beyond the dtype's range.
    """
    from .kernel import FLAGS, NON_FINITE

    unclamped = flags.copy()
    unclamped[FLAGS.index("clamp")], unclamped[FLAGS.index("write_aovs")] = 0, 1
    out, aov_buffer, _ = _run_kernel(samples, table, w, unclamped)
    flat, index = _first(~(np.isfinite(out).all(axis=-1) & np.isfinite(aov_buffer).all(axis=(0, 2))), leading)
    one = (*(a[flat : flat + 1] for a in samples[:4]), *samples[4:])
    dtype = out.dtype
    where = f"overflows {dtype} at sample {index}"

    def finite(lights: slice) -> bool:
        some = {name: a[:, lights] if a.ndim == 3 else a for name, a in w.items()}
        return not _run_kernel(one, table[lights], some, unclamped)[2][NON_FINITE]  # type: ignore[arg-type]

    if not finite(slice(0, 0)):
        return InputError(f"the emission plus the global ambient term {where}", key="material")
    for k, key in enumerate(light_keys):
        if not finite(slice(k, k + 1)):
            return InputError(f"its contribution {where} (its attenuation 1/(k_c + k_l d + k_q d^2) or its "
                              "intensities times the reflectances are too large)", key=key)
    return InputError(f"the sum of the lights' contributions {where}", key="lights")


def _raise_for_counters(counters: np.ndarray, samples: _Samples, leading: tuple[int, ...]) -> None:
    """Raise `InputError` for what the kernel counted: refused samples, then zero attenuations.

    A refused sample is named by `_check_samples`. (Where the kernel's rounding of a squared length differs
    from numpy's at the very ends of the dtype's range, ``_check_samples`` may find nothing: the kernel
    shaded that sample like any other.)
    """
    from .kernel import REFUSED, ZERO_ATTENUATION

    if counters[REFUSED]:
        _check_samples(samples[0], samples[1], leading)
    if counters[ZERO_ATTENUATION]:
        raise InputError(
            f"attenuation k_c + k_l d + k_q d^2 is zero at {counters[ZERO_ATTENUATION]} sample-light pairs "
            "(a sample at the position of a light with k_c = 0)", key="lights")


def shade(
    points: npt.ArrayLike,
    normals: npt.ArrayLike,
    lights: Sequence[object],
    material: Material | Sequence[Material],
    model: LightModel | None = None,
    eye: npt.ArrayLike = (0.0, 0.0, 0.0),
    view_direction: npt.ArrayLike = (0.0, 0.0, 1.0),
    back_material: Material | Sequence[Material] | None = None,
    aovs: bool = False,
    material_ids: npt.ArrayLike | None = None,
    front_facing: npt.ArrayLike | None = None,
    weights: ShadingWeights | None = None,
) -> np.ndarray | tuple[np.ndarray, dict[str, np.ndarray]]:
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
        Before the kernel runs, keyed by the argument: wrong types, shapes or dtypes; ``weights`` that are
        not `ShadingWeights` of shape (M, L, 3) etc. for these materials and lights; a weight (a material
        value times a light's) beyond the dtype's range. After it (from what it counted): NaN or infinite
        samples, coordinates whose squared distances overflow the dtype, normals too short or too long to
        normalise; a sample where a light's attenuation is zero; a radiance that overflows the dtype (keyed
        by the light whose contribution overflows). Or (``model.gl_limits``) GL parameters out of range
        (`LightModel.check_limits`: keyed ``materials[i].shininess``, i counting the front materials and
        then the back ones, or ``lights[i].exponent``). No output then.
    """
    from .kernel import FLAGS, NON_FINITE

    model = LightModel.slides() if model is None else model
    if not isinstance(model, LightModel):
        raise TypeError(f"model: expected a LightModel, got {model!r}")
    aovs = as_flag(aovs, "aovs")
    points = _as_samples(points, "points")
    normals = _as_samples(normals, "normals")
    if points.shape != normals.shape:
        raise InputError(f"shape must equal points' {points.shape}", key="normals", value=normals.shape)
    dtype = np.result_type(points.dtype, normals.dtype)
    leading = points.shape[:-1]
    n = int(np.prod(leading, dtype=np.int64))
    front, back = _front_and_back(material, back_material)
    materials = front + back
    ids = _material_rows(material_ids, len(front), leading)
    eye_array = np.array(as_triple(eye, "eye"), dtype=dtype)
    if not (np.abs(eye_array) <= coordinate_limit(dtype)).all():
        raise InputError(f"must be within ±{coordinate_limit(dtype):.3g} for {dtype} samples", key="eye", value=eye)
    view_array = np.array(as_direction(view_direction, "view_direction"), dtype=dtype)
    lights = _as_list(lights, "lights", "lights")
    table, shaded, ambient = pack_lights(lights)
    model.check_limits(materials, lights)
    light_keys = [f"lights[{i}]" for i, light in enumerate(lights) if not isinstance(light, AmbientLight)]
    material_keys = [_material_key(row, len(front), material, back_material) for row in range(len(materials))]
    table = _checked_table(table, light_keys, dtype)
    w = _kernel_weights(weights, materials, shaded, ambient, model, (material_keys, light_keys), dtype)
    flat_points = np.ascontiguousarray(points.reshape(n, 3), dtype=dtype)
    flat_normals = np.ascontiguousarray(normals.reshape(n, 3), dtype=dtype)
    facing = _front_facing(front_facing, flat_points, flat_normals, eye_array, view_array, model, leading)
    flags = dict(blinn=model.specular == "blinn", local_viewer=model.local_viewer, two_sided=model.two_sided,
                 separate_specular=model.separate_specular, clamp=model.clamp == "final", write_aovs=aovs)
    flag_array = np.array([flags[name] for name in FLAGS], dtype=np.int64)
    samples = (flat_points, flat_normals, ids, facing, eye_array, view_array)
    out, aov_buffer, counters = _run_kernel(samples, table, w, flag_array)
    _raise_for_counters(counters, samples, leading)
    if counters[NON_FINITE]:
        raise _overflow_error(samples, table, w, flag_array, light_keys, leading)
    radiance = out.reshape(leading + (3,))
    if not aovs:
        return radiance
    return radiance, {name: aov_buffer[k].reshape(leading + (3,)) for k, name in enumerate(AOV_NAMES)}


def _front_facing(
    front_facing: npt.ArrayLike | None, points: np.ndarray, normals: np.ndarray, eye: np.ndarray,
    view: np.ndarray, model: LightModel, leading: tuple[int, ...],
) -> np.ndarray:
    """(n,) bool: which samples are front-facing (all of them unless the lighting is two-sided).

    Always n long: the kernel reads every entry.
    """
    n = points.shape[0]
    if not model.two_sided:
        return _filled(n, np.bool_, 1)
    if front_facing is not None:
        facing = _as_array(front_facing, "front_facing")
        if facing.shape != leading or facing.dtype != np.bool_:
            raise InputError(f"expected a bool array of shape {leading}", key="front_facing",
                             value=f"{facing.dtype} {facing.shape}")
        return np.ascontiguousarray(facing.reshape(n))
    with np.errstate(all="ignore"):  # samples the kernel will refuse may overflow here
        towards_viewer = (eye - points) if model.local_viewer else view
        dots: np.ndarray = np.einsum("ij,ij->i", normals, np.broadcast_to(towards_viewer, normals.shape))
    return dots >= 0
