"""The slide model written the obvious way in numpy: whole-image arrays, one pass per light.

The floor of the benchmark: what a user gets without a compiled kernel. Same formula as `phonglab.shade`
with ``LightModel.slides()`` (Phong r·v, local viewer, attenuation, spot cone and exponent, no clamp), in the
dtype of the inputs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["shade_numpy"]


def _unit(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    length = np.sqrt(np.sum(vectors * vectors, axis=-1, keepdims=True))
    return vectors / length, length[..., 0]


def shade_numpy(points: np.ndarray, normals: np.ndarray, lights: Sequence[object], material, model,
                eye=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(..., 3) radiance of the slide model at (..., 3) ``points`` with ``normals``; see the module doc."""
    from phonglab import AmbientLight, DirectionalLight, PointLight, SpotLight

    if model.specular != "phong" or not model.local_viewer or model.two_sided or model.clamp != "none":
        raise ValueError(f"the numpy floor implements the slide model only, got {model!r}")
    dtype = points.dtype
    cast = lambda values: np.asarray(values, dtype=np.float64).astype(dtype)  # noqa: E731
    r_a, r_d, r_s = (np.asarray(getattr(material, name)) for name in ("ambient", "diffuse", "specular"))
    sigma = dtype.type(material.shininess)
    n, _ = _unit(normals)
    v, _ = _unit(cast(eye) - points)
    ambient = np.asarray(model.global_ambient, dtype=np.float64)
    for light in lights:
        if isinstance(light, AmbientLight):
            ambient = ambient + np.asarray(light.colour)
    colour = np.empty_like(points)
    colour[...] = cast(np.asarray(material.emission) + r_a * ambient)
    zero = dtype.type(0)
    for light in lights:
        if isinstance(light, AmbientLight):
            continue
        if isinstance(light, DirectionalLight):
            d = np.broadcast_to(cast([-c for c in light.direction]), points.shape)
            scale = np.ones(points.shape[:-1], dtype)
        elif isinstance(light, (PointLight, SpotLight)):
            d, dist = _unit(cast(light.position) - points)
            k_c, k_l, k_q = (dtype.type(k) for k in light.attenuation)
            scale = 1 / (k_c + (k_l + k_q * dist) * dist)
            if isinstance(light, SpotLight) and light.cutoff != 180.0:
                cosine = -np.sum(d * cast(light.direction), axis=-1)
                spot = np.maximum(cosine, zero) ** dtype.type(light.exponent)
                scale = scale * np.where(cosine >= dtype.type(light.cos_cutoff), spot, zero)
        else:
            raise TypeError(f"expected a light, got {light!r}")
        n_dot_d = np.sum(n * d, axis=-1)
        r = 2 * n_dot_d[..., None] * n - d
        r_dot_v = np.maximum(np.sum(r * v, axis=-1), zero)
        lit = n_dot_d > zero
        diffuse = np.where(lit, n_dot_d, zero)
        specular = np.where(lit, r_dot_v ** sigma, zero)
        colour += scale[..., None] * (cast(r_a * np.asarray(light.ambient))
                                      + diffuse[..., None] * cast(r_d * np.asarray(light.diffuse))
                                      + specular[..., None] * cast(r_s * np.asarray(light.specular)))
    return colour
