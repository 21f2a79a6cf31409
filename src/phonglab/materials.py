"""Surface materials: the reflectances R_a, R_d, R_s, the emission E and the shininess σ of the slides."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ._validate import as_nonnegative, as_triple

__all__ = ["Material", "GL_SHININESS_MAX"]

GL_SHININESS_MAX = 128.0
"""Largest shininess ``glMaterialf(GL_SHININESS)`` accepts."""


@dataclass(frozen=True)
class Material:
    """A Phong material in linear RGB (1.0 = the slides' unit reflectance).

    Parameters
    ----------
    ambient
        Ambient reflectance R_a, linear RGB. OpenGL's default (0.2, 0.2, 0.2).
    diffuse
        Diffuse (Lambert) reflectance R_d, linear RGB. OpenGL's default (0.8, 0.8, 0.8).
    specular
        Specular reflectance R_s, linear RGB. OpenGL's default (0, 0, 0).
    emission
        Emitted radiance E, linear RGB. OpenGL's default (0, 0, 0).
    shininess
        Specular exponent σ ≥ 0 (dimensionless). OpenGL's default 0; OpenGL accepts at most 128, which
        ``LightModel.opengl()`` enforces when shading.
    """

    ambient: tuple[float, float, float] = (0.2, 0.2, 0.2)
    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shininess: float = field(default=0.0)

    def __post_init__(self) -> None:
        for name in ("ambient", "diffuse", "specular", "emission"):
            object.__setattr__(self, name, as_triple(getattr(self, name), f"Material.{name}"))
        object.__setattr__(self, "shininess", as_nonnegative(self.shininess, "Material.shininess"))

    def replace(self, **changes: object) -> "Material":
        """Return a copy with ``changes`` applied (validated again)."""
        return replace(self, **changes)
