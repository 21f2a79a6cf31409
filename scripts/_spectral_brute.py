"""Spectral shading the brute-force way: the model evaluated at every wavelength, then integrated.

For each wavelength λ_k of the grid the kernel shades the scene with scalar weights R_t(λ_k)·I_t,i(λ_k)
(three wavelengths at a time, one per channel), and the (..., K) spectral radiance is integrated to
working-space RGB with the grid's colour matching functions. Phong's geometric factors are recomputed for
every wavelength, which is exactly the work the factorised weights of `phonglab.spectra` avoid; the two must
agree to rounding.

The spectra come from `phonglab.spectra.Colorimetry`'s public upsampling (``reflectance_from_RGB``,
``light_from_RGB``), the same functions spectral mode applies to RGB triples.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["BruteForceSpectral"]


class BruteForceSpectral:
    """The per-wavelength weights of one scene (one material, RGB lights), ready to shade."""

    def __init__(self, lights: Sequence[object], material, model, colorimetry) -> None:
        from phonglab import AmbientLight

        self.lights = list(lights)
        self.material = material
        self.model = model
        grid = colorimetry.grid
        self.count = len(grid)
        shaded = [light for light in lights if not isinstance(light, AmbientLight)]
        reflectance = lambda rgb: colorimetry.reflectance_from_RGB(rgb).values  # noqa: E731
        emitted = lambda rgb: colorimetry.light_from_RGB(rgb).values  # noqa: E731
        self.R = {t: reflectance(getattr(material, t)) for t in ("ambient", "diffuse", "specular")}  # (K,)
        self.E = emitted(material.emission)
        self.I = {t: np.array([emitted(getattr(light, t)) for light in shaded]).reshape(len(shaded), self.count)
                  for t in ("ambient", "diffuse", "specular")}  # (L, K)
        ambient = emitted(model.global_ambient)
        for light in lights:
            if isinstance(light, AmbientLight):
                ambient = ambient + emitted(light.colour)
        self.G = ambient
        # (K, 3): the RGB of a unit spike at each wavelength, i.e. the integration weights.
        self.to_rgb = colorimetry.RGB(np.eye(self.count))

    def _weights(self, ks: np.ndarray):
        from phonglab import ShadingWeights

        rows = lambda a: np.repeat(a[None], 2, axis=0)  # front and back material rows  # noqa: E731
        return ShadingWeights(
            ambient=rows(self.R["ambient"][ks][None, :] * self.I["ambient"][:, ks]),
            diffuse=rows(self.R["diffuse"][ks][None, :] * self.I["diffuse"][:, ks]),
            specular=rows(self.R["specular"][ks][None, :] * self.I["specular"][:, ks]),
            emission=rows(self.E[ks]),
            global_ambient=rows(self.R["ambient"][ks] * self.G[ks]),
            shininess=np.full(2, float(self.material.shininess)),
        )

    def shade(self, points: np.ndarray, normals: np.ndarray, eye=(0.0, 0.0, 0.0)) -> np.ndarray:
        """(..., 3) float64 working-space RGB, shaded one wavelength per channel and integrated."""
        from phonglab import shade

        rgb = np.zeros(points.shape, dtype=np.float64)
        flat = rgb.reshape(-1, 3)
        for start in range(0, self.count, 3):
            ks = np.arange(start, min(start + 3, self.count))
            padded = np.resize(ks, 3)  # a last group of 1 or 2 wavelengths repeats; the extra channels are dropped
            radiance = shade(points, normals, self.lights, self.material, self.model, eye=eye,
                             weights=self._weights(padded))
            flat += radiance.reshape(-1, 3)[:, : len(ks)] @ self.to_rgb[ks]
        return rgb
