"""`shade`: the Phong model evaluated at arbitrary surface samples, arrays in and arrays out.

This is the public entry to the compiled kernel (`phonglab.shading.kernel`, where the model's formula is
written out): it checks and flattens the inputs, packs the lights and the per-term weights
(`phonglab.shading.weights`), calls the kernel once and turns its problem counters into errors. The kernel
(and numba) is imported on the first call, so importing this module stays light.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from .._validate import as_direction, as_triple
from ..errors import InputError
from ..model.light_model import LightModel
from ..model.materials import Material
from .weights import AOV_NAMES, ShadingWeights, pack_lights, rgb_weights

__all__ = ["shade"]

_WEIGHT_NAMES = ("ambient", "diffuse", "specular", "emission", "global_ambient", "shininess")
"""The `ShadingWeights` fields, as the kernel takes them."""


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


def _front_and_back(
    material: Material | Sequence[Material], back_material: Material | Sequence[Material] | None
) -> tuple[list[Material], list[Material]]:
    """The front materials and as many back materials (the front ones where none are given)."""
    front = [material] if isinstance(material, Material) else list(material)
    for index, m in enumerate(front):
        if not isinstance(m, Material):
            raise TypeError(f"material[{index}]: expected a Material, got {m!r}")
    if not front:
        raise InputError("the material sequence is empty", key="material")
    if back_material is None:
        return front, front
    if isinstance(back_material, Material):
        return front, [back_material] * len(front)
    back = list(back_material)
    if len(back) != len(front) or not all(isinstance(m, Material) for m in back):
        raise InputError(f"expected a Material or {len(front)} Materials", key="back_material", value=back_material)
    return front, back


def _material_rows(material_ids: object, count: int, leading: tuple[int, ...]) -> np.ndarray:
    """(n,) int32 indices into the ``count`` front materials, from an integer array of shape ``leading``."""
    n = int(np.prod(leading, dtype=np.int64))
    if material_ids is None:
        if count > 1:
            raise InputError("required when several materials are given", key="material_ids")
        return np.zeros(n, dtype=np.int32)
    ids = np.asarray(material_ids)
    if ids.shape != leading:
        raise InputError(f"shape must be {leading}", key="material_ids", value=ids.shape)
    if not np.issubdtype(ids.dtype, np.integer):
        raise TypeError(f"material_ids: dtype must be an integer type, got {ids.dtype}")
    if ids.size and (ids.min() < 0 or ids.max() >= count):
        bad = ids[(ids < 0) | (ids >= count)].flat[0]
        raise InputError(f"must be in [0, {count - 1}]", key="material_ids", value=int(bad))
    return np.ascontiguousarray(ids.reshape(n), dtype=np.int32)


def _raise_for_counters(counters: np.ndarray, points: np.ndarray, normals: np.ndarray) -> None:
    """Raise `InputError` for the first problem the kernel counted.

    The problems are non-finite samples, zero normals and a zero attenuation.
    """
    from .kernel import BAD_INPUT, ZERO_ATTENUATION, ZERO_NORMAL

    if counters[BAD_INPUT]:
        for name, array in (("points", points), ("normals", normals)):
            bad = ~np.isfinite(array).all(axis=-1)
            if bad.any():
                index = tuple(int(i) for i in np.argwhere(bad)[0])
                raise InputError(f"{int(bad.sum())} samples are NaN or infinite, first at {index}", key=name,
                                 value=array[index])
    if counters[ZERO_NORMAL]:
        index = tuple(int(i) for i in np.argwhere(np.all(normals == 0, axis=-1))[0])
        raise InputError(f"{counters[ZERO_NORMAL]} normals have zero length, first at {index}", key="normals")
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
        For wrong shapes or dtypes, NaN or infinite samples, zero-length normals, a sample where a light's
        attenuation is zero, or (``model.gl_limits``) GL parameters out of range
        (`LightModel.check_limits`: keyed ``materials[i].shininess``, i counting the front materials and
        then the back ones, or ``lights[i].exponent``). No output then.
    """
    from .kernel import FLAGS, shade_kernel  # numba loads here, on first use

    model = LightModel.slides() if model is None else model
    if not isinstance(model, LightModel):
        raise TypeError(f"model: expected a LightModel, got {model!r}")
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
    view_array = np.array(as_direction(view_direction, "view_direction"), dtype=dtype)
    table, shaded, ambient = pack_lights(list(lights), dtype)
    model.check_limits(materials, lights)
    weights = rgb_weights(materials, shaded, ambient, model) if weights is None else weights
    flat_points = np.ascontiguousarray(points.reshape(n, 3), dtype=dtype)
    flat_normals = np.ascontiguousarray(normals.reshape(n, 3), dtype=dtype)
    facing = _front_facing(front_facing, flat_points, flat_normals, eye_array, view_array, model, leading)
    flags = dict(blinn=model.specular == "blinn", local_viewer=model.local_viewer, two_sided=model.two_sided,
                 separate_specular=model.separate_specular, clamp=model.clamp == "final", write_aovs=aovs)
    out = np.empty((n, 3), dtype=dtype)
    aov_buffer = np.empty((4, n, 3) if aovs else (4, 1, 3), dtype=dtype)
    w = {name: np.ascontiguousarray(getattr(weights, name), dtype=dtype) for name in _WEIGHT_NAMES}
    counters = shade_kernel(
        flat_points, flat_normals, ids, facing, table, w["ambient"], w["diffuse"], w["specular"], w["emission"],
        w["global_ambient"], w["shininess"], eye_array, view_array,
        np.array([flags[name] for name in FLAGS], dtype=np.int64), out, aov_buffer,
    )
    _raise_for_counters(counters, points, normals)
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
        return np.ones(n, dtype=np.bool_)
    if front_facing is not None:
        facing = np.asarray(front_facing)
        if facing.shape != leading or facing.dtype != np.bool_:
            raise InputError(f"expected a bool array of shape {leading}", key="front_facing",
                             value=f"{facing.dtype} {facing.shape}")
        return np.ascontiguousarray(facing.reshape(n))
    towards_viewer = (eye - points) if model.local_viewer else view
    dots: np.ndarray = np.einsum("ij,ij->i", normals, np.broadcast_to(towards_viewer, normals.shape))
    return dots >= 0
