"""The compiled shading kernel (numba): Phong's model at every sample, for every light — the only hot loop.

Per sample p with unit normal n and light i, the slides write

    colour = E + G_a·R_a + Σ_i att_i · spot_i · (R_a·I_a,i + R_d·(n·d_i)·I_d,i + R_s·f_i·(r_i·v)^σ·I_s,i)

with d_i the unit vector from p to light i, r_i = 2(n·d_i)n − d_i (or ĥ_i = (d_i + v)/‖d_i + v‖ with n·ĥ_i for
Blinn), v the unit vector towards the viewer, f_i = 1 where n·d_i > 0 and 0 elsewhere (diffuse and specular
are 0 for light behind the surface), att_i = 1/(k_c + k_l‖p−l‖ + k_q‖p−l‖²) for positional lights (1 for
directional ones) and spot_i = (s·(p−l)/‖p−l‖)^τ inside the cone, 0 outside, 1 for cut-off 180.

The products R ⊙ I come in as weights (`ShadingWeights`), so RGB and spectral mode share this loop. Nothing
here validates: `phonglab.shading.shade` checks the inputs and turns the kernel's counters into errors.

**Variants.** `shade_kernel` compiles one variant per specular model (Phong or Blinn) and set of light kinds
present (directional, point, spot: a spot light with cut-off 180 is a point light), on first use, and keeps
it in numba's on-disk cache: only one specular term is computed, a point light never pays the spot factor's
power, a directional light computes no distance, and the loops of absent light kinds are not compiled. A
scene compiles only the variant it uses (at most 2 × 7 per dtype exist).

Scalars are annotated ``float``: numba compiles one specialisation per dtype (float32 or float64) from the
arrays it is given, and the annotations only serve the type checker. numba's on-disk cache is keyed on this
file: the constants read from `weights` and the inlined `_fastmath` functions are compiled in, so after
editing those in a source checkout, touch this file (or clear its ``__pycache__``).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numba
import numpy as np

from ._fastmath import like, power, prefer_vector_width, select
from .weights import COS_CUTOFF, EXPONENT, HAS_SPOT, KC, KL, KQ, POSITIONAL, SX, SY, SZ, X, Y, Z

__all__ = ["BAD_INPUT", "FLAGS", "KINDS", "ZERO_ATTENUATION", "ZERO_NORMAL", "light_kinds", "shade_kernel",
           "variant"]

FLAGS = ("blinn", "local_viewer", "two_sided", "separate_specular", "clamp", "write_aovs")
"""The (6,) int64 ``flags`` argument of `shade_kernel`, in this order (non-zero: on)."""
_BLINN, _LOCAL_VIEWER, _TWO_SIDED, _SEPARATE, _CLAMP, _WRITE_AOVS = range(len(FLAGS))

KINDS = ("directional", "point", "spot")
"""The kinds of light a variant has loops for (`light_kinds`)."""

BAD_INPUT, ZERO_NORMAL, ZERO_ATTENUATION = range(3)
"""Indices of the counters `shade_kernel` returns (a sample with a problem is shaded black and counted)."""

_FASTMATH = {"nsz", "arcp", "contract", "reassoc"}
"""LLVM fast-math flags of the kernel (no ``nnan``/``ninf``: non-finite samples are detected, not assumed away)."""

_BLOCK = 128
"""Samples per block. The kernel copies a block into per-component arrays so the loop over samples for one
light has no branches and vectorises."""

_CHUNK = 32
"""Blocks per task of the parallel loop, which allocates its scratch rows once per task."""

@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _lit_terms(scale: float, nx: float, ny: float, nz: float, dx: float, dy: float, dz: float,
               vx: float, vy: float, vz: float, sigma: float, blinn: bool) -> tuple[float, float]:
    """Return att·spot·(n·d) and att·spot·f·(r·v)^σ (Blinn: (n·ĥ)^σ) for the unit vector d towards the light.

    ``blinn`` is a compile-time constant in every variant, so only one specular term is computed.
    """
    zero = like(nx, 0)
    n_dot_d = nx * dx + ny * dy + nz * dz
    lit = n_dot_d > zero  # light behind the surface (n·d ≤ 0): no diffuse, no specular
    if blinn:  # n·ĥ with h = d + v
        hx, hy, hz = dx + vx, dy + vy, dz + vz
        h_length = np.sqrt(hx * hx + hy * hy + hz * hz)
        cosine = (nx * hx + ny * hy + nz * hz) * select(h_length > zero, like(nx, 1) / h_length, zero)
    else:  # r·v with r = 2(n·d)n − d
        twice = n_dot_d + n_dot_d
        cosine = (twice * nx - dx) * vx + (twice * ny - dy) * vy + (twice * nz - dz) * vz
    specular = power(max(cosine, zero), sigma)
    return select(lit, scale * n_dot_d, zero), select(lit, scale * specular, zero)


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _towards(px: float, py: float, pz: float, lx: float, ly: float, lz: float, k_c: float, k_l: float,
             k_q: float) -> tuple[float, float, float, float, float, bool]:
    """Return the way from p to the light at l: d, ‖p − l‖, att and whether att's denominator is ≤ 0.

    d is the unit vector from p to l, att = 1/(k_c + k_l‖p−l‖ + k_q‖p−l‖²) (0 where the denominator is ≤ 0).
    """
    zero = like(px, 0)
    one = like(px, 1)
    dx, dy, dz = lx - px, ly - py, lz - pz
    dist = np.sqrt(dx * dx + dy * dy + dz * dz)
    denominator = k_c + (k_l + k_q * dist) * dist
    att = select(denominator > zero, one / denominator, zero)
    inv = select(dist > zero, one / dist, zero)  # one rounding: (r·v)^σ and the spot's power amplify d's error
    return dx * inv, dy * inv, dz * inv, dist, att, denominator <= zero


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _point_light(count: int, p: np.ndarray, nrm: np.ndarray, v: np.ndarray, sigma: np.ndarray,
                 light: np.ndarray, blinn: bool, g_a: np.ndarray, g_d: np.ndarray, g_s: np.ndarray) -> int:
    """Write the factors att, att·(n·d), att·f·(r·v)^σ of a point light; return the zero attenuations."""
    lx, ly, lz, k_c, k_l, k_q = light[X], light[Y], light[Z], light[KC], light[KL], light[KQ]
    zero_attenuation = like(lx, 0)  # counted in the samples' type: an int64 sum would halve the vector width
    for j in range(count):
        dx, dy, dz, _, att, bad = _towards(p[0, j], p[1, j], p[2, j], lx, ly, lz, k_c, k_l, k_q)
        g_a[j] = att
        g_d[j], g_s[j] = _lit_terms(att, nrm[0, j], nrm[1, j], nrm[2, j], dx, dy, dz, v[0, j], v[1, j], v[2, j],
                                    sigma[j], blinn)
        zero_attenuation += select(bad, like(lx, 1), like(lx, 0))
    return int(zero_attenuation)


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _spot_light(count: int, p: np.ndarray, nrm: np.ndarray, v: np.ndarray, sigma: np.ndarray,
                light: np.ndarray, blinn: bool, g_a: np.ndarray, g_d: np.ndarray, g_s: np.ndarray) -> int:
    """As `_point_light`, times spot = (−s·d)^τ inside the cone (cos ≥ cos δ), 0 outside."""
    lx, ly, lz, k_c, k_l, k_q = light[X], light[Y], light[Z], light[KC], light[KL], light[KQ]
    sx, sy, sz, cos_cutoff, tau = light[SX], light[SY], light[SZ], light[COS_CUTOFF], light[EXPONENT]
    zero = like(lx, 0)
    zero_attenuation = zero  # in the samples' type, as in `_point_light`
    for j in range(count):
        dx, dy, dz, dist, att, bad = _towards(p[0, j], p[1, j], p[2, j], lx, ly, lz, k_c, k_l, k_q)
        cosine = -(sx * dx + sy * dy + sz * dz)
        inside = (cosine >= cos_cutoff) & (dist > zero)
        scale = att * select(inside, power(max(cosine, zero), tau), zero)
        g_a[j] = scale
        g_d[j], g_s[j] = _lit_terms(scale, nrm[0, j], nrm[1, j], nrm[2, j], dx, dy, dz, v[0, j], v[1, j],
                                    v[2, j], sigma[j], blinn)
        zero_attenuation += select(bad, like(lx, 1), zero)
    return int(zero_attenuation)


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _directional_light(count: int, nrm: np.ndarray, v: np.ndarray, sigma: np.ndarray, light: np.ndarray,
                       blinn: bool, g_a: np.ndarray, g_d: np.ndarray, g_s: np.ndarray) -> None:
    """Write the factors 1, n·d, f·(r·v)^σ of a directional light (d: its unit vector towards the light)."""
    one = like(light[X], 1)
    length = np.sqrt(light[X] * light[X] + light[Y] * light[Y] + light[Z] * light[Z])
    inv = select(length > like(length, 0), one / length, like(length, 0))
    dx, dy, dz = light[X] * inv, light[Y] * inv, light[Z] * inv
    for j in range(count):
        g_a[j] = one
        g_d[j], g_s[j] = _lit_terms(one, nrm[0, j], nrm[1, j], nrm[2, j], dx, dy, dz, v[0, j], v[1, j], v[2, j],
                                    sigma[j], blinn)


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _clamp01(x: float) -> float:
    """Return ``x`` clamped to [0, 1], in ``x``'s type."""
    return min(max(x, like(x, 0)), like(x, 1))


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _load_block(
    start: int, count: int, points: np.ndarray, normals: np.ndarray, material_ids: np.ndarray,
    front_facing: np.ndarray, eye: np.ndarray, view: np.ndarray, n_front: int,
    local_viewer: bool, two_sided: bool, p: np.ndarray, nrm: np.ndarray, v: np.ndarray, mat: np.ndarray,
) -> tuple[int, int]:
    """Copy samples [start, start + count) into per-component rows.

    Writes positions, unit (and for back faces flipped) normals, the unit vector to the viewer and the
    material row. A sample that is not finite or has a zero normal is shaded black and counted. Returns (bad inputs,
    zero normals).
    """
    zero = like(eye[0], 0)
    one = like(eye[0], 1)
    bad_input = zero_normal = zero  # counted in the samples' type, as in `_point_light`
    for j in range(count):  # branch-free, so that it vectorises: every array is read at every i
        i = start + j
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        finite = (np.isfinite(px) & np.isfinite(py) & np.isfinite(pz)
                  & np.isfinite(nx) & np.isfinite(ny) & np.isfinite(nz))
        length = np.sqrt(nx * nx + ny * ny + nz * nz)
        back = two_sided & (not front_facing[i])
        usable = finite & (length != zero)
        bad_input += select(finite, zero, one)
        zero_normal += select(finite & (length == zero), one, zero)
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
        mat[j] = material_ids[i] + select(back, n_front, material_ids.dtype.type(0))
    return int(bad_input), int(zero_normal)


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _finish(i: int, j: int, m: int, ambient: np.ndarray, primary: np.ndarray, highlight: np.ndarray,
            emission: np.ndarray, global_ambient: np.ndarray, clamp: bool, separate: bool, write_aovs: bool,
            out: np.ndarray, aovs: np.ndarray) -> None:
    """Write sample i's radiance (and AOVs) from column j of the accumulated terms, with material row m."""
    for c in range(3):
        e = emission[m, c]
        a = ambient[c, j] + global_ambient[m, c]
        lit = e + a + primary[c, j]
        if clamp and separate:
            out[i, c] = _clamp01(_clamp01(lit) + _clamp01(highlight[c, j]))
        elif clamp:
            out[i, c] = _clamp01(lit + highlight[c, j])
        else:
            out[i, c] = lit + highlight[c, j]
        if write_aovs:
            aovs[0, i, c] = e
            aovs[1, i, c] = a
            aovs[2, i, c] = primary[c, j]
            aovs[3, i, c] = highlight[c, j]


def _build(blinn: bool, directional: bool, point: bool, spot: bool) -> Callable[..., np.ndarray]:
    """Compile-on-first-call one variant of the kernel, with `shade_kernel`'s arguments.

    ``blinn`` and the kinds are closure constants, which numba folds (and its on-disk cache keys on): only
    one specular term is computed, and the loops of absent light kinds are pruned before compilation. The
    other flags are read at run time, outside the loops over samples or as selects inside them, so that
    they multiply neither the variants nor their compile time. Without AOVs the terms are summed into one
    accumulator (two with a separately clamped specular term).
    """

    @numba.njit(parallel=True, cache=True, fastmath=_FASTMATH, error_model="numpy")
    def kernel(points: np.ndarray, normals: np.ndarray, material_ids: np.ndarray, front_facing: np.ndarray,
               lights: np.ndarray, w_ambient: np.ndarray, w_diffuse: np.ndarray, w_specular: np.ndarray,
               emission: np.ndarray, global_ambient: np.ndarray, shininess: np.ndarray, eye: np.ndarray,
               view: np.ndarray, flags: np.ndarray, out: np.ndarray, aovs: np.ndarray,
               ) -> np.ndarray:  # pragma: no cover (numba)
        local_viewer, two_sided = flags[_LOCAL_VIEWER] != 0, flags[_TWO_SIDED] != 0
        separate, clamp, write_aovs = flags[_SEPARATE] != 0, flags[_CLAMP] != 0, flags[_WRITE_AOVS] != 0
        separately = clamp and separate
        n_samples = points.shape[0]
        n_lights = lights.shape[0]
        n_front = material_ids.dtype.type(w_ambient.shape[0] // 2)
        n_blocks = (n_samples + _BLOCK - 1) // _BLOCK
        n_chunks = (n_blocks + _CHUNK - 1) // _CHUNK
        counters = np.zeros((n_chunks, 3), dtype=np.int64)
        dtype = out.dtype
        for chunk in numba.prange(n_chunks):
            prefer_vector_width(512)  # AVX-512's registers where the CPU has them
            p = np.empty((3, _BLOCK), dtype)
            nrm = np.empty((3, _BLOCK), dtype)
            v = np.empty((3, _BLOCK), dtype)
            sigma = np.empty(_BLOCK, dtype)
            mat = np.empty(_BLOCK, np.int32)
            g_a = np.empty(_BLOCK, dtype)
            g_d = np.empty(_BLOCK, dtype)
            g_s = np.empty(_BLOCK, dtype)
            # the accumulated terms: ambient, diffuse, specular with AOVs; else ambient + diffuse in `primary`
            # and the specular term in `highlight` (both in `primary` unless clamped separately)
            ambient = np.empty((3, _BLOCK), dtype)
            primary = np.empty((3, _BLOCK), dtype)
            highlight = np.empty((3, _BLOCK), dtype)
            bad_input = zero_normal = zero_attenuation = 0
            for b in range(chunk * _CHUNK, min(n_blocks, (chunk + 1) * _CHUNK)):
                start = b * _BLOCK
                count = min(_BLOCK, n_samples - start)
                for c in range(3):
                    for j in range(count):
                        ambient[c, j] = primary[c, j] = highlight[c, j] = 0
                bad, zero = _load_block(start, count, points, normals, material_ids, front_facing, eye, view,
                                        n_front, local_viewer, two_sided, p, nrm, v, mat)
                uniform = True
                for j in range(count):
                    uniform = uniform and mat[j] == mat[0]
                if uniform:  # a broadcast, not a gather
                    for j in range(count):
                        sigma[j] = shininess[mat[0]]
                else:
                    for j in range(count):
                        sigma[j] = shininess[mat[j]]
                for k in range(n_lights):
                    light = lights[k]
                    if directional and light[POSITIONAL] == 0:
                        _directional_light(count, nrm, v, sigma, light, blinn, g_a, g_d, g_s)
                    elif spot and light[HAS_SPOT] != 0:
                        zero_attenuation += _spot_light(count, p, nrm, v, sigma, light, blinn, g_a, g_d, g_s)
                    elif point:
                        zero_attenuation += _point_light(count, p, nrm, v, sigma, light, blinn, g_a, g_d, g_s)
                    if uniform:  # one loop per row written, so that it vectorises
                        for c in range(3):
                            wa, wd = w_ambient[mat[0], k, c], w_diffuse[mat[0], k, c]
                            ws = w_specular[mat[0], k, c]
                            if write_aovs:
                                for j in range(count):
                                    ambient[c, j] += g_a[j] * wa
                                for j in range(count):
                                    primary[c, j] += g_d[j] * wd
                            elif separately:
                                for j in range(count):
                                    primary[c, j] += g_a[j] * wa + g_d[j] * wd
                            else:
                                for j in range(count):
                                    primary[c, j] += g_a[j] * wa + g_d[j] * wd + g_s[j] * ws
                            if write_aovs or separately:
                                for j in range(count):
                                    highlight[c, j] += g_s[j] * ws
                    else:
                        for c in range(3):
                            for j in range(count):
                                m = mat[j]
                                ambient[c, j] += g_a[j] * w_ambient[m, k, c]
                                primary[c, j] += g_d[j] * w_diffuse[m, k, c]
                                highlight[c, j] += g_s[j] * w_specular[m, k, c]
                if uniform:  # the material's terms as scalars, so that the loop vectorises
                    for j in range(count):
                        _finish(start + j, j, mat[0], ambient, primary, highlight, emission, global_ambient,
                                clamp, separate, write_aovs, out, aovs)
                else:
                    for j in range(count):
                        _finish(start + j, j, mat[j], ambient, primary, highlight, emission, global_ambient,
                                clamp, separate, write_aovs, out, aovs)
                bad_input += bad
                zero_normal += zero
            counters[chunk, BAD_INPUT] = bad_input
            counters[chunk, ZERO_NORMAL] = zero_normal
            counters[chunk, ZERO_ATTENUATION] = zero_attenuation
        total = np.zeros(3, dtype=np.int64)
        for chunk in range(n_chunks):  # not counters.sum(axis=0), which costs a second of compilation
            for c in range(3):
                total[c] += counters[chunk, c]
        return total

    return kernel


variant = cache(_build)
"""The variant for (``blinn``, then `KINDS` as bools), built once per process."""


def light_kinds(lights: np.ndarray) -> tuple[bool, bool, bool]:
    """Which of `KINDS` occur in the (L, `LIGHT_COLUMNS`) light table (a spot light without a cone is a point)."""
    positional = lights[:, POSITIONAL] != 0
    spot = positional & (lights[:, HAS_SPOT] != 0)
    return bool((~positional).any()), bool((positional & ~spot).any()), bool(spot.any())


def shade_kernel(
    points: np.ndarray, normals: np.ndarray, material_ids: np.ndarray, front_facing: np.ndarray,
    lights: np.ndarray, w_ambient: np.ndarray, w_diffuse: np.ndarray, w_specular: np.ndarray,
    emission: np.ndarray, global_ambient: np.ndarray, shininess: np.ndarray, eye: np.ndarray, view: np.ndarray,
    flags: np.ndarray, out: np.ndarray, aovs: np.ndarray,
) -> np.ndarray:
    """Shade samples into ``out`` (and ``aovs``) with the `variant` for ``flags`` and these lights' kinds.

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
    kernel = variant(bool(flags[_BLINN]), *light_kinds(lights))
    return kernel(points, normals, material_ids, front_facing, lights, w_ambient, w_diffuse, w_specular,
                  emission, global_ambient, shininess, eye, view, flags, out, aovs)
