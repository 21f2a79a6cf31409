"""Surface materials: the reflectances R_a, R_d, R_s, the emission E and the shininess σ of the slides."""

from __future__ import annotations

from dataclasses import dataclass, replace

from .._validate import as_nonnegative, as_triple

__all__ = ["Material", "GL_SHININESS_MAX", "GL_MATERIALS"]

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
        `LightModel.check_material` enforces under ``gl_limits`` (scene loading and `shade` call it).
    """

    ambient: tuple[float, float, float] = (0.2, 0.2, 0.2)
    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shininess: float = 0.0

    def __post_init__(self) -> None:
        for name in ("ambient", "diffuse", "specular", "emission"):
            object.__setattr__(self, name, as_triple(getattr(self, name), name))
        object.__setattr__(self, "shininess", as_nonnegative(self.shininess, "shininess"))

    def replace(self, **changes: object) -> Material:
        """Return a copy with ``changes`` applied (validated again)."""
        return replace(self, **changes)  # type: ignore[arg-type]


_Triple = tuple[float, float, float]


def _gl(ambient: _Triple, diffuse: _Triple, specular: _Triple, shininess_fraction: float) -> Material:
    return Material(ambient, diffuse, specular, shininess=GL_SHININESS_MAX * shininess_fraction)


GL_MATERIALS: dict[str, Material] = {
    "emerald": _gl((0.0215, 0.1745, 0.0215), (0.07568, 0.61424, 0.07568), (0.633, 0.727811, 0.633), 0.6),
    "jade": _gl((0.135, 0.2225, 0.1575), (0.54, 0.89, 0.63), (0.316228, 0.316228, 0.316228), 0.1),
    "obsidian": _gl((0.05375, 0.05, 0.06625), (0.18275, 0.17, 0.22525), (0.332741, 0.328634, 0.346435), 0.3),
    "pearl": _gl((0.25, 0.20725, 0.20725), (1.0, 0.829, 0.829), (0.296648, 0.296648, 0.296648), 0.088),
    "ruby": _gl((0.1745, 0.01175, 0.01175), (0.61424, 0.04136, 0.04136), (0.727811, 0.626959, 0.626959), 0.6),
    "turquoise": _gl((0.1, 0.18725, 0.1745), (0.396, 0.74151, 0.69102), (0.297254, 0.30829, 0.306678), 0.1),
    "brass": _gl((0.329412, 0.223529, 0.027451), (0.780392, 0.568627, 0.113725),
                 (0.992157, 0.941176, 0.807843), 0.21794872),
    "bronze": _gl((0.2125, 0.1275, 0.054), (0.714, 0.4284, 0.18144), (0.393548, 0.271906, 0.166721), 0.2),
    "chrome": _gl((0.25, 0.25, 0.25), (0.4, 0.4, 0.4), (0.774597, 0.774597, 0.774597), 0.6),
    "copper": _gl((0.19125, 0.0735, 0.0225), (0.7038, 0.27048, 0.0828), (0.256777, 0.137622, 0.086014), 0.1),
    "gold": _gl((0.24725, 0.1995, 0.0745), (0.75164, 0.60648, 0.22648), (0.628281, 0.555802, 0.366065), 0.4),
    "silver": _gl((0.19225, 0.19225, 0.19225), (0.50754, 0.50754, 0.50754), (0.508273, 0.508273, 0.508273), 0.4),
    "black plastic": _gl((0.0, 0.0, 0.0), (0.01, 0.01, 0.01), (0.5, 0.5, 0.5), 0.25),
    "cyan plastic": _gl((0.0, 0.1, 0.06), (0.0, 0.50980392, 0.50980392), (0.50196078, 0.50196078, 0.50196078), 0.25),
    "green plastic": _gl((0.0, 0.0, 0.0), (0.1, 0.35, 0.1), (0.45, 0.55, 0.45), 0.25),
    "red plastic": _gl((0.0, 0.0, 0.0), (0.5, 0.0, 0.0), (0.7, 0.6, 0.6), 0.25),
    "white plastic": _gl((0.0, 0.0, 0.0), (0.55, 0.55, 0.55), (0.7, 0.7, 0.7), 0.25),
    "yellow plastic": _gl((0.0, 0.0, 0.0), (0.5, 0.5, 0.0), (0.6, 0.6, 0.5), 0.25),
    "black rubber": _gl((0.02, 0.02, 0.02), (0.01, 0.01, 0.01), (0.4, 0.4, 0.4), 0.078125),
    "cyan rubber": _gl((0.0, 0.05, 0.05), (0.4, 0.5, 0.5), (0.04, 0.7, 0.7), 0.078125),
    "green rubber": _gl((0.0, 0.05, 0.0), (0.4, 0.5, 0.4), (0.04, 0.7, 0.04), 0.078125),
    "red rubber": _gl((0.05, 0.0, 0.0), (0.5, 0.4, 0.4), (0.7, 0.04, 0.04), 0.078125),
    "white rubber": _gl((0.05, 0.05, 0.05), (0.5, 0.5, 0.5), (0.7, 0.7, 0.7), 0.078125),
    "yellow rubber": _gl((0.05, 0.05, 0.0), (0.5, 0.5, 0.4), (0.7, 0.7, 0.04), 0.078125),
}
"""The classic OpenGL material table (ambient, diffuse, specular, shininess × 128), taken as linear RGB."""
