"""The shading kernel as it was before its variants (one generic kernel, the flags read at run time): a reference.

phonglab's `phonglab.shading.kernel.shade_kernel` compiles one variant per combination of flags and light
kinds; this is the single kernel it replaced (commit 19fadcf's ``shading/kernel.py``, unchanged but for its
imports), kept so that tests can compare the two on random inputs. Same arguments as
`phonglab.shading.kernel.shade_kernel`; its counters are those of the time (bad inputs, zero normals, zero
attenuations: `BAD_INPUT`…), where today's kernel counts refused samples, zero attenuations and non-finite
results.
"""

from __future__ import annotations

import numba
import numpy as np

from phonglab.shading._fastmath import like, power, select
from phonglab.shading.weights import COS_CUTOFF, EXPONENT, HAS_SPOT, KC, KL, KQ, POSITIONAL, SX, SY, SZ, X, Y, Z

__all__ = ["shade_kernel"]

FLAGS = ("blinn", "local_viewer", "two_sided", "separate_specular", "clamp", "write_aovs")
"""The (6,) int64 ``flags`` argument of `shade_kernel`, in this order (non-zero: on)."""
_BLINN, _LOCAL_VIEWER, _TWO_SIDED, _SEPARATE, _CLAMP, _WRITE_AOVS = range(len(FLAGS))

BAD_INPUT, ZERO_NORMAL, ZERO_ATTENUATION = range(3)
"""Indices of the counters `shade_kernel` returns (a sample with a problem is shaded black and counted)."""

_FASTMATH = {"nsz", "arcp", "contract", "reassoc"}
"""LLVM fast-math flags of the kernel (no ``nnan``/``ninf``: non-finite samples are detected, not assumed away)."""

_BLOCK = 128
"""Samples per block. The kernel copies a block into per-component arrays so the loop over samples for one
light has no branches and vectorises."""


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _light_factors(
    px: float, py: float, pz: float, nx: float, ny: float, nz: float, vx: float, vy: float, vz: float,
    sigma: float, positional: float, lx: float, ly: float, lz: float, sx: float, sy: float, sz: float,
    cos_cutoff: float, tau: float, k_c: float, k_l: float, k_q: float, has_spot: bool, blinn: bool,
) -> tuple[float, float, float, bool]:
    """Return the geometric factors of one light at one sample, as the slides write them.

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
def _clamp01(x: float) -> float:
    """Return ``x`` clamped to [0, 1], in ``x``'s type."""
    return min(max(x, like(x, 0)), like(x, 1))


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _load_block(
    start: int, count: int, points: np.ndarray, normals: np.ndarray, material_ids: np.ndarray,
    front_facing: np.ndarray, eye: np.ndarray, view: np.ndarray, shininess: np.ndarray, n_front: int,
    local_viewer: bool, two_sided: bool, p: np.ndarray, nrm: np.ndarray, v: np.ndarray, sigma: np.ndarray,
    mat: np.ndarray,
) -> tuple[int, int]:
    """Copy samples [start, start + count) into per-component rows.

    Writes positions, unit (and for back faces flipped) normals, the unit vector to the viewer, material row
    and σ. A sample that is not finite or has a zero normal is shaded black and counted. Returns (bad inputs,
    zero normals).
    """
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
def shade_kernel(
    points: np.ndarray, normals: np.ndarray, material_ids: np.ndarray, front_facing: np.ndarray,
    lights: np.ndarray, w_ambient: np.ndarray, w_diffuse: np.ndarray, w_specular: np.ndarray,
    emission: np.ndarray, global_ambient: np.ndarray, shininess: np.ndarray, eye: np.ndarray, view: np.ndarray,
    flags: np.ndarray, out: np.ndarray, aovs: np.ndarray,
) -> np.ndarray:
    """Shade samples into ``out`` (and ``aovs``); return the three problem counters.

    Parameters
    ----------
    points, normals
        (n, 3) contiguous sample positions and normals (float32 or float64, the same dtype as ``out``).
    material_ids
        (n,) int32 rows of the front materials.
    front_facing
        (n,) bool, read for every sample.
    lights
        (L, `LIGHT_COLUMNS`) table from `pack_lights`.
    w_ambient, w_diffuse, w_specular
        (2M, L, 3) weights, front materials then back ones.
    emission, global_ambient
        (2M, 3) weights.
    shininess
        (2M,) σ.
    eye, view
        (3,) viewer position and unit vector towards an infinite viewer.
    flags
        (6,) int64, see `FLAGS`.
    out
        (n, 3) radiance, written.
    aovs
        (4, n, 3) per-term buffers in `AOV_NAMES` order, written when the ``write_aovs`` flag is set
        (else (4, 1, 3), untouched).

    Returns
    -------
    numpy.ndarray
        (3,) int64 counts of bad inputs, zero normals and zero attenuations (indices `BAD_INPUT`…).
    """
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
            positional, lx, ly, lz = light[POSITIONAL], light[X], light[Y], light[Z]
            sx, sy, sz, cos_cutoff, tau = light[SX], light[SY], light[SZ], light[COS_CUTOFF], light[EXPONENT]
            k_c, k_l, k_q = light[KC], light[KL], light[KQ]
            has_spot = light[HAS_SPOT] != 0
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
        counters[b, BAD_INPUT] = bad_input
        counters[b, ZERO_NORMAL] = zero_normal
        counters[b, ZERO_ATTENUATION] = zero_attenuation
    total: np.ndarray = counters.sum(axis=0)
    return total
