"""A plain float64 numpy transcription of OpenGL 2.1 lighting (section 2.14.1), a third opinion.

It is written from the specification's equations, term by term, and is used to check the Mesa
harness itself and to show where Mesa departs from the specification.  It takes the same
light and material dicts as ``helpers/mesa.py``.

Equation (2.1) for the primary colour, with ``srm`` the material's specular exponent::

    c_pri = e_cm + a_cm * a_cs
          + sum_i att_i * spot_i * ( a_cm * a_cli + (n . VP_pli) d_cm * d_cli
                                    + f_i (n . h_i)^srm  s_cm * s_cli )

where ``x . y`` is the dot product clamped below at 0 (the spec's "⊙"), ``f_i`` is 1 where
``n ⊙ VP_pli`` is not 0 and 0 otherwise, and ``h_i = VP_pli + (0, 0, 1)`` (infinite viewer) or
``VP_pli + VP_e`` (local viewer, ``VP_e`` the unit vector from the vertex to the eye), normalised.
With ``GL_SEPARATE_SPECULAR_COLOR`` the specular sum goes to the secondary colour instead.
``att_i`` is 1 for a light at infinity (w = 0) and ``1 / (k0 + k1 d + k2 d^2)`` otherwise, ``d`` the
distance from the vertex to the light; ``spot_i`` is 1 for cut-off 180, else
``(P_pliV ⊙ s_dli)^srli`` inside the cone (``P_pliV . s_dli >= cos(crli)``) and 0 outside.
A light position (x, y, z, w) with w != 0 is the point (x/w, y/w, z/w); with w = 0, VP_pli is the
unit vector of (x, y, z).  Section 2.1.1 sets 0^0 = 1.  Two-sided lighting with a back-facing
primitive uses the back material and the negated normal.  Colour clamping (section 2.14.6, with
ARB_color_buffer_float's controls) clamps primary and secondary colours to [0, 1] each; the
colour sum (section 3.10) adds them and the fragment clamp clamps the sum.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from helpers.mesa import light_parameters, material_parameters


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _pow(base: np.ndarray, exponent: float) -> np.ndarray:
    """base ** exponent with 0^0 = 1 (section 2.1.1); numpy already does that."""
    return np.power(base, exponent)


def light_terms(points, normals, light: Mapping[str, Any], index: int, local_viewer: bool):
    """One light's factors at each sample.

    Returns (parameters, att_i * spot_i, n ⊙ VP_pli, n ⊙ h_i, f_i), each factor of shape (N,).
    """
    p = light_parameters(light, index)
    pos = np.asarray(p["position"], dtype=np.float64)
    if pos[3] == 0.0:
        vp = np.broadcast_to(_unit(pos[:3]), points.shape)
        att = np.ones(len(points))
    else:
        to_light = pos[:3] / pos[3] - points
        d = np.linalg.norm(to_light, axis=-1)
        vp = to_light / d[:, None]
        att = 1.0 / (p["constant_attenuation"] + p["linear_attenuation"] * d + p["quadratic_attenuation"] * d * d)
    if p["spot_cutoff"] == 180.0:
        spot = np.ones(len(points))
    else:
        sd = _unit(np.asarray(p["spot_direction"], dtype=np.float64))
        cos_angle = -vp @ sd  # P_pli -> V is -VP_pli
        inside = cos_angle >= np.cos(np.radians(p["spot_cutoff"]))
        spot = np.where(inside, _pow(np.maximum(cos_angle, 0.0), float(p["spot_exponent"])), 0.0)
    if local_viewer:
        h = _unit(vp + _unit(-points))
    else:
        h = _unit(vp + np.array([0.0, 0.0, 1.0]))
    n_dot_vp = np.maximum(np.einsum("ij,ij->i", normals, vp), 0.0)
    n_dot_h = np.maximum(np.einsum("ij,ij->i", normals, h), 0.0)
    f = (n_dot_vp != 0.0).astype(np.float64)
    return p, att * spot, n_dot_vp, n_dot_h, f


def shade(
    points,
    normals,
    lights: Sequence[Mapping[str, Any]],
    material: Mapping[str, Any] | None = None,
    back_material: Mapping[str, Any] | None = None,
    *,
    global_ambient=(0.2, 0.2, 0.2),
    local_viewer: bool = False,
    two_sided: bool = False,
    separate_specular: bool = False,
    clamp: bool = True,
    back_facing=None,
    parts: bool = False,
):
    """GL 2.1 lit colour, (N, 3) float64; with ``parts`` also (primary, secondary) before clamping."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    normals = _unit(np.asarray(normals, dtype=np.float64).reshape(-1, 3))
    n = len(points)
    back = np.zeros(n, bool) if back_facing is None else np.broadcast_to(np.asarray(back_facing, bool), (n,))
    use_back = back & two_sided
    primary = np.zeros((n, 3))
    secondary = np.zeros((n, 3))
    ga = np.asarray(global_ambient, dtype=np.float64)[:3]
    for side, mat_in in ((False, material), (True, back_material if back_material is not None else material)):
        sel = use_back == side
        if not np.any(sel):
            continue
        m = {k: np.asarray(v, dtype=np.float64)[:3] if k != "shininess" else float(v)
             for k, v in material_parameters(mat_in).items()}
        pts, nrm = points[sel], (-normals[sel] if side else normals[sel])
        pri = np.broadcast_to(m["emission"] + m["ambient"] * ga, (len(pts), 3)).copy()
        sec = np.zeros((len(pts), 3))
        for i, light in enumerate(lights):
            p, att_spot, n_dot_vp, n_dot_h, f = light_terms(pts, nrm, light, i, local_viewer)
            a, d, s = (np.asarray(p[k], dtype=np.float64)[:3] for k in ("ambient", "diffuse", "specular"))
            pri += att_spot[:, None] * (m["ambient"] * a + n_dot_vp[:, None] * m["diffuse"] * d)
            spec = (att_spot * f * _pow(n_dot_h, m["shininess"]))[:, None] * m["specular"] * s
            if separate_specular:
                sec += spec
            else:
                pri += spec
        primary[sel] = pri
        secondary[sel] = sec
    if clamp:
        colour = np.clip(np.clip(primary, 0, 1) + np.clip(secondary, 0, 1), 0, 1)
    else:
        colour = primary + secondary
    return (colour, primary, secondary) if parts else colour
