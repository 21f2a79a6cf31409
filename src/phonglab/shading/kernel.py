"""The compiled shading kernel (numba): Phong's model at every sample, for every light — the only hot loop.

Per sample p with unit normal n and light i, the slides write

    colour = E + G_a·R_a + Σ_i att_i · spot_i · (R_a·I_a,i + R_d·(n·d_i)·I_d,i + R_s·f_i·(r_i·v)^σ·I_s,i)

with d_i the unit vector from p to light i, r_i = 2(n·d_i)n − d_i (or ĥ_i = (d_i + v)/‖d_i + v‖ with n·ĥ_i for
Blinn), v the unit vector towards the viewer, f_i = 1 where n·d_i > 0 and 0 elsewhere (diffuse and specular
are 0 for light behind the surface), att_i = 1/(k_c + k_l‖p−l‖ + k_q‖p−l‖²) for positional lights (1 for
directional ones) and spot_i = (s·(p−l)/‖p−l‖)^τ inside the cone, 0 outside, 1 for cut-off 180.

The products R ⊙ I come in as weights (`ShadingWeights`), so RGB and spectral mode share this loop. Nothing
here raises: the kernel counts the samples `phonglab.shading.shade` would refuse, the sample-light pairs
with a zero attenuation and the non-finite results, and ``shade`` turns the counts into errors.

**Design.** The kernel works on blocks of `_BLOCK` samples held in one scratch array of rows (`_ROWS`). A
block's points and normals are copied from the (n, 3) arrays into x, y, z rows (with unsigned indices, so that
LLVM vectorises the stride-3 reads and writes with shuffles), checked, normalised and completed with the
unit vector to the viewer, σ and the material rows (`_load_block`); then, for each light, one loop of the
light's kind writes its three factors (att·spot, att·spot·(n·d), att·spot·f·(r·v)^σ) for the block, and one
loop adds them, times the weights of each material present in the block (a select per material, so a block
of one material makes one pass), into twelve rows of terms (emission, ambient, diffuse, specular × RGB;
without AOVs, the light terms go into fewer sums: `_add_light`); `_finish` sums the terms into the radiance,
which is copied out (with the AOVs). Every loop over samples has no branches and vectorises; the loops over
a block's rows have a compile-time trip count (a last, partial block is padded), so LLVM compiles no
remainder loops for them. The parts get the scratch and the light table whole, with offsets and indices, not
views (numba updates a view's reference count, an atomic instruction on a count the threads share, and those
of the arrays of a part that calls another), and the kernel asks for the next block's lines (`_AHEAD`). A
block of one material without AOVs adds each light's terms in one loop without selects (`_add_light_uniform`).

**Compile time.** Each part is a function of its own, compiled once per process and signature, with no Python
or C entry point (`_PART`), and marked ``noinline`` (`no_inline`): numba links a callee's code into its
caller's module, and a loop inlined there would be optimised and compiled to machine code again. The kernel
allocates nothing (its scratch comes from `_scratch`) and returns its counters as a tuple.

**Variants.** `variant` compiles one kernel per specular model (Phong or Blinn) and set of light kinds present
(directional, point, spot: a spot light with cut-off 180 is a point light), on first use, and keeps it in
numba's on-disk cache: only one specular term is computed, a point light never pays the spot factor's power,
a directional light computes no distance. Each kind's loop (`_positional_loop`, `_directional_loop`) is
compiled once per process for every variant that uses it; the loops of absent light kinds are not compiled.
A scene compiles only the variant it uses (at most 2 × 7 per dtype exist).

**Threads.** The kernel is serial and releases the GIL (``nogil``): `shade_kernel` splits the blocks into
ranges and runs them with `phonglab.shading._threads.map_ranges` on ``numba.get_num_threads()`` threads,
which compiles in about half the time of numba's ``parallel=True``. Each sample's result depends on nothing
but its own inputs, so it is the same for any split.

Scalars are annotated ``float``: numba compiles one specialisation per dtype (float32 or float64) from the
arrays it is given, and the annotations only serve the type checker. numba's on-disk cache is keyed on this
file: the constants read from `weights` and the `_fastmath` functions are compiled in, so after editing those
in a source checkout, touch this file (or clear its ``__pycache__``; a commit that changes them edits it too).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

from ._fastmath import like, no_inline, power, prefer_vector_width, prefetch_lines, select
from ._threads import map_ranges
from .weights import COS_CUTOFF, EXPONENT, HAS_SPOT, KC, KL, KQ, POSITIONAL, SX, SY, SZ, X, Y, Z, coordinate_limit

__all__ = ["FLAGS", "KINDS", "NON_FINITE", "REFUSED", "ZERO_ATTENUATION", "light_kinds", "shade_kernel",
           "variant"]

FLAGS = ("blinn", "local_viewer", "two_sided", "separate_specular", "clamp", "write_aovs")
"""The (6,) int64 ``flags`` argument of `shade_kernel`, in this order (non-zero: on)."""
_BLINN, _LOCAL_VIEWER, _TWO_SIDED, _SEPARATE, _CLAMP, _WRITE_AOVS = range(len(FLAGS))

KINDS = ("directional", "point", "spot")
"""The kinds of light a variant has loops for (`light_kinds`)."""

REFUSED, ZERO_ATTENUATION, NON_FINITE = range(3)
"""Indices of the counters `shade_kernel` returns: samples that ``shade`` refuses (a point not finite or beyond
±`coordinate_limit`, a normal not finite or whose squared length is not a normal number of the dtype),
sample-light pairs whose attenuation's denominator is ≤ 0, and radiance values (one per channel) that are not
finite or, when AOVs are written, have a term that is not. A sample whose point or normal is not finite, or whose
normal is zero, is shaded black."""

_FASTMATH = {"nsz", "arcp", "contract", "reassoc"}
"""LLVM fast-math flags of the kernel (no ``nnan``/``ninf``: non-finite samples are detected, not assumed away)."""

_BLOCK = 256
"""Samples per block: the scratch (`_ROWS` rows, 25 KiB in float32) stays in the L1 cache, and the calls of the
parts (each array passed as about ten arguments) cost little beside their loops (128 took about 7 % longer)."""

_TERMS = 4
"""Rows of terms per channel: emission, ambient, diffuse, specular (`AOV_NAMES` order)."""


_U1, _U2, _U3 = np.uint64(1), np.uint64(2), np.uint64(3)
"""Unsigned index steps: the loops index the (3n,) arrays with unsigned integers, for which numba emits no
wrap-around of negative indices, so that LLVM sees the stride-3 access and vectorises it with shuffles."""

_F = TypeVar("_F", bound=Callable[..., Any])


_PART: dict[str, Any] = dict(nogil=True, cache=True, fastmath=_FASTMATH, error_model="numpy",
                             no_cpython_wrapper=True, no_cfunc_wrapper=True)
"""numba options of the kernel's parts: called only from compiled code, so without Python or C entry points
(each would be one more piece of machine code to generate)."""


def _jit(function: _F) -> _F:
    """Compile ``function`` (on first call) as a part of the kernel, with `_PART`."""
    return cast(_F, numba.njit(function, **_PART))

_PX, _PY, _PZ, _NX, _NY, _NZ, _VX, _VY, _VZ, _SIGMA, _GA, _GD, _GS, _TERM = (r * _BLOCK for r in range(14))
_ROWS = 13 + 3 * _TERMS
"""Where the rows of a block's scratch start: position, unit normal, unit vector to the viewer (x, y, z each),
σ, a light's three factors (`_positional_loop`…), then the terms (`_TERMS` × RGB, term t channel c at
``_TERM + (3t + c) · _BLOCK``).

The scratch is one (`_ROWS` · `_BLOCK`,) array: a row starts at a multiple of `_BLOCK`, a compile-time
constant, so that LLVM sees that the rows do not overlap and vectorises the loops over them without checking
at run time whether they alias (it gives up on a loop that needs more than eight such checks). The loops over
a block's rows run over all `_BLOCK` columns, a compile-time trip count (a last, partial block is padded), so
that LLVM compiles no remainder loops."""

_ZEROS = _TERM + 6 * _BLOCK
"""The zeros `_finish` reads for the terms `_add_light` does not keep apart (the red diffuse row, always 0)."""


@_jit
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
        h_length = math.sqrt(hx * hx + hy * hy + hz * hz)
        cosine = (nx * hx + ny * hy + nz * hz) * select(h_length > zero, like(nx, 1) / h_length, zero)
    else:  # r·v with r = 2(n·d)n − d
        twice = n_dot_d + n_dot_d
        cosine = (twice * nx - dx) * vx + (twice * ny - dy) * vy + (twice * nz - dz) * vz
    specular = power(select(cosine > zero, cosine, zero), sigma)
    return select(lit, scale * n_dot_d, zero), select(lit, scale * specular, zero)


@_jit
def _towards(px: float, py: float, pz: float, lx: float, ly: float, lz: float, k_c: float, k_l: float,
             k_q: float) -> tuple[float, float, float, float, float, bool]:
    """Return the way from p to the light at l: d, ‖p − l‖, att and whether att's denominator is ≤ 0.

    d is the unit vector from p to l, att = 1/(k_c + k_l‖p−l‖ + k_q‖p−l‖²) (0 where the denominator is ≤ 0).
    """
    zero = like(px, 0)
    one = like(px, 1)
    dx, dy, dz = lx - px, ly - py, lz - pz
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    denominator = k_c + (k_l + k_q * dist) * dist
    att = select(denominator > zero, one / denominator, zero)
    inv = select(dist > zero, one / dist, zero)  # one rounding: (r·v)^σ and the spot's power amplify d's error
    return dx * inv, dy * inv, dz * inv, dist, att, denominator <= zero


def _positional_loop(blinn: bool, spot: bool) -> Callable[..., float]:
    """Compile-on-first-call the loop of a point light, or with ``spot`` of a spot light.

    ``blinn`` (the specular model) and ``spot`` are closure constants: a point light's loop has no spot factor.
    """

    @_jit
    def loop(rows: np.ndarray, lights: np.ndarray, k: int) -> float:  # pragma: no cover (numba)
        """Write light ``k``'s factors att·spot, att·spot·(n·d), att·spot·f·(r·v)^σ into the `_G` rows.

        spot is 1 for a point light, and for a spot light (−s·d)^τ inside its cone (cos ≥ cos δ), 0 outside.

        Returns the zero attenuations among the block's samples (its padding, whose position is NaN, has
        none).
        """
        prefer_vector_width(512)  # AVX-512's registers where the CPU has them
        no_inline()
        lx, ly, lz = lights[k, X], lights[k, Y], lights[k, Z]
        k_c, k_l, k_q = lights[k, KC], lights[k, KL], lights[k, KQ]
        sx, sy, sz = lights[k, SX], lights[k, SY], lights[k, SZ]
        cos_cutoff, tau = lights[k, COS_CUTOFF], lights[k, EXPONENT]
        zero, one = like(lx, 0), like(lx, 1)
        zero_attenuation = zero  # counted in the samples' type: an int64 sum would halve the vector width
        for j in range(_BLOCK):
            dx, dy, dz, dist, att, bad = _towards(rows[_PX + j], rows[_PY + j],
                                                  rows[_PZ + j], lx, ly, lz, k_c, k_l, k_q)
            scale = att
            if spot:
                cosine = -(sx * dx + sy * dy + sz * dz)
                inside = (cosine >= cos_cutoff) & (dist > zero)
                scale = att * select(inside, power(select(cosine > zero, cosine, zero), tau), zero)
            rows[_GA + j] = scale
            rows[_GD + j], rows[_GS + j] = _lit_terms(
                scale, rows[_NX + j], rows[_NY + j], rows[_NZ + j], dx, dy, dz,
                rows[_VX + j], rows[_VY + j], rows[_VZ + j],
                rows[_SIGMA + j], blinn)
            zero_attenuation += select(bad, one, zero)
        return float(zero_attenuation)

    return loop


def _directional_loop(blinn: bool) -> Callable[..., float]:
    """The loop of a directional light: factors 1, n·d, f·(r·v)^σ (d: its unit vector towards the light)."""

    @_jit
    def loop(rows: np.ndarray, lights: np.ndarray, k: int) -> float:  # pragma: no cover (numba)
        """Write light ``k``'s factors into the `_G` rows; return 0 (no attenuation to be zero)."""
        prefer_vector_width(512)
        no_inline()
        x, y, z = lights[k, X], lights[k, Y], lights[k, Z]
        zero, one = like(x, 0), like(x, 1)
        length = math.sqrt(x * x + y * y + z * z)
        inv = select(length > zero, one / length, zero)
        dx, dy, dz = x * inv, y * inv, z * inv
        for j in range(_BLOCK):
            rows[_GA + j] = one
            rows[_GD + j], rows[_GS + j] = _lit_terms(
                one, rows[_NX + j], rows[_NY + j], rows[_NZ + j], dx, dy, dz,
                rows[_VX + j], rows[_VY + j], rows[_VZ + j],
                rows[_SIGMA + j], blinn)
        return float(zero)

    return loop


# The loops of each kind for each specular model, compiled on first call; module globals, not closure
# variables of the kernel: numba's on-disk cache keys a closure on its variables, and a dispatcher pickles
# differently in every process.
_directional_phong, _directional_blinn = _directional_loop(False), _directional_loop(True)
_point_phong, _point_blinn = _positional_loop(False, False), _positional_loop(True, False)
_spot_phong, _spot_blinn = _positional_loop(False, True), _positional_loop(True, True)


@_jit
def _deinterleave(points: np.ndarray, normals: np.ndarray, start: int, count: int,
                  rows: np.ndarray) -> None:  # pragma: no cover (numba)
    """Copy samples [start, start + count) of the flat (3n,) points and normals into their rows, then pad."""
    prefer_vector_width(512)
    no_inline()
    base = _U3 * np.uint64(start)
    for j in range(count):  # unsigned indices: no wrap-around selects, so LLVM vectorises the stride-3 reads
        k = base + _U3 * np.uint64(j)
        rows[_PX + j], rows[_PY + j], rows[_PZ + j] = points[k], points[k + _U1], points[k + _U2]
        rows[_NX + j], rows[_NY + j], rows[_NZ + j] = normals[k], normals[k + _U1], normals[k + _U2]
    last = count - 1
    for j in range(count, _BLOCK):
        rows[_PX + j], rows[_PY + j], rows[_PZ + j] = rows[_PX + last], rows[_PY + last], rows[_PZ + last]
        rows[_NX + j], rows[_NY + j], rows[_NZ + j] = rows[_NX + last], rows[_NY + last], rows[_NZ + last]


@_jit
def _interleave(rows: np.ndarray, row: int | np.int64, base: int, count: int,
                flat: np.ndarray) -> None:  # pragma: no cover (numba)
    """Copy the first ``count`` columns of the x, y, z rows from ``rows[row]`` on into ``flat[base:]``, as xyz."""
    prefer_vector_width(512)
    no_inline()
    x, y, z = np.uint64(row), np.uint64(row + _BLOCK), np.uint64(row + 2 * _BLOCK)
    for j in range(count):
        k = np.uint64(base) + _U3 * np.uint64(j)
        flat[k], flat[k + _U1], flat[k + _U2] = rows[x + np.uint64(j)], rows[y + np.uint64(j)], rows[z + np.uint64(j)]


_AHEAD = 1
"""Blocks ahead of the one being shaded whose cache lines the kernel asks for: the CPU's prefetchers start too
late for loops that take far longer than the load (2 took about 5 % longer: the lines leave the L1 cache)."""


@_jit
def _prefetch_block(start: int, points: np.ndarray, normals: np.ndarray, material_ids: np.ndarray,
                    front_facing: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover (numba)
    """Ask for the cache lines of the block from sample ``start`` on (`_AHEAD`); compiles faster as a part."""
    no_inline()
    prefetch_lines(points, 3 * start, 3 * _BLOCK)
    prefetch_lines(normals, 3 * start, 3 * _BLOCK)
    prefetch_lines(out, 3 * start, 3 * _BLOCK)
    prefetch_lines(material_ids, start, _BLOCK)
    prefetch_lines(front_facing, start, _BLOCK)


@_jit
def _load_block(
    start: int, count: int, material_ids: np.ndarray, front_facing: np.ndarray, shininess: np.ndarray,
    eye: np.ndarray, view: np.ndarray, limits: np.ndarray, n_front: int, local_viewer: bool, two_sided: bool,
    rows: np.ndarray, mat: np.ndarray,
) -> float:  # pragma: no cover (numba)
    """Complete the rows of samples [start, start + count), whose points and normals `_deinterleave` copied.

    Writes positions (NaN for the rest of the block), unit (and for back faces flipped) normals, the unit
    vector to the viewer, the material rows (``mat``, a back face's counted from ``n_front``) and σ. A sample
    that is not finite or has a zero normal is shaded black (its normal and position written as 0). Returns
    how many of the ``count`` samples lie outside ``limits`` (coordinate limit, then the range of the normals'
    squared length). It calls no other part (see **Design**).
    """
    prefer_vector_width(512)
    no_inline()
    for j in range(count):
        i = np.uint64(start) + np.uint64(j)
        mat[j] = material_ids[i] + select(two_sided & (not front_facing[i]), n_front, material_ids.dtype.type(0))
    for j in range(count, _BLOCK):
        mat[j] = mat[count - 1]
    zero = like(eye[0], 0)
    one = like(eye[0], 1)
    limit, shortest, longest = limits[0], limits[1], limits[2]
    eye_x, eye_y, eye_z, view_x, view_y, view_z = eye[0], eye[1], eye[2], view[0], view[1], view[2]
    refused = zero  # counted in the samples' type, as in the light loops
    for j in range(_BLOCK):  # branch-free, so that it vectorises
        px, py, pz = rows[_PX + j], rows[_PY + j], rows[_PZ + j]
        nx, ny, nz = rows[_NX + j], rows[_NY + j], rows[_NZ + j]
        finite = (math.isfinite(px) & math.isfinite(py) & math.isfinite(pz)
                  & math.isfinite(nx) & math.isfinite(ny) & math.isfinite(nz))
        squared = nx * nx + ny * ny + nz * nz
        length = math.sqrt(squared)
        accepted = ((abs(px) <= limit) & (abs(py) <= limit) & (abs(pz) <= limit)
                    & (squared >= shortest) & (squared <= longest))  # False for NaN
        refused += select(accepted | (j >= count), zero, one)
        usable = finite & (length != zero)
        scale = select(usable, select(mat[j] >= n_front, -one, one) / length, zero)  # GL_NORMALIZE; −n: back
        px, py, pz = select(usable, px, zero), select(usable, py, zero), select(usable, pz, zero)
        rows[_PX + j], rows[_PY + j], rows[_PZ + j] = px, py, pz
        rows[_NX + j], rows[_NY + j], rows[_NZ + j] = nx * scale, ny * scale, nz * scale
        ex, ey, ez = eye_x - px, eye_y - py, eye_z - pz
        to_eye = math.sqrt(ex * ex + ey * ey + ez * ez)
        inverse = select(to_eye > zero, one / to_eye, zero)
        rows[_VX + j] = select(local_viewer, ex * inverse, view_x)
        rows[_VY + j] = select(local_viewer, ey * inverse, view_y)
        rows[_VZ + j] = select(local_viewer, ez * inverse, view_z)
    for j in range(_BLOCK):  # a loop of its own: a gather keeps the loop above from vectorising
        rows[_SIGMA + j] = shininess[mat[j]]
    nan = like(eye[0], math.nan)
    for j in range(count, _BLOCK):  # the padding's distance to a light is NaN: never a zero attenuation
        rows[_PX + j] = nan
    return float(refused)


@_jit
def _start_block(mat: np.ndarray, found: np.ndarray, emission: np.ndarray, global_ambient: np.ndarray, sums: int,
                 rows: np.ndarray) -> int:  # pragma: no cover (numba)
    """Find the block's distinct material rows (into ``found``) and start its terms; return how many there are.

    Sets the emission and ambient rows to each sample's material's, `_ZEROS` and the rows kept for ``sums`` to 0.
    """
    prefer_vector_width(512)
    no_inline()
    uniform = True
    for j in range(_BLOCK):
        uniform &= mat[j] == mat[0]
    found[0] = mat[0]
    distinct = 1
    for j in range(0 if uniform else _BLOCK):
        seen = False
        for q in range(distinct):
            seen |= found[q] == mat[j]
        if not seen:
            found[distinct] = mat[j]
            distinct += 1
    zero = like(rows[0], 0)
    for r in range(_ZEROS, _ZEROS + _BLOCK):  # every sample's emission and ambient are set below
        rows[r] = zero
    kept = _TERM + (7 if sums == 3 else 9 if sums == 2 else 12) * _BLOCK  # the other rows of terms kept apart
    for r in range(kept, _ROWS * _BLOCK):
        rows[r] = zero
    for q in range(distinct):
        m = found[q]
        for c in range(3):
            e, a = emission[m, c], global_ambient[m, c]
            re, ra = _TERM + c * _BLOCK, _TERM + (3 + c) * _BLOCK
            for j in range(_BLOCK):
                here = mat[j] == m
                rows[re + j] = select(here, e, rows[re + j])
                rows[ra + j] = select(here, a, rows[ra + j])
    return distinct


@_jit
def _add_light(mat: np.ndarray, found: np.ndarray, distinct: int, k: int, w_ambient: np.ndarray, w_diffuse: np.ndarray,
               w_specular: np.ndarray, sums: int, rows: np.ndarray) -> None:  # pragma: no cover (numba)
    """Add light ``k``'s factors (the `_GA` rows), times each material's weights, to the rows of terms.

    ``sums`` says how many of them are kept apart: 3 (ambient, diffuse, specular: for AOVs), 2 (ambient plus
    diffuse, specular: for a separately clamped specular term) or 1 (all three in the ambient rows, the others
    unused). Fewer sums, fewer rows read and written per sample. (A block of one material with one sum
    takes `_add_light_uniform`.)
    """
    prefer_vector_width(512)
    no_inline()
    zero = like(rows[0], 0)
    for q in range(distinct):
        m = found[q]
        for c in range(3):
            wa, wd, ws = w_ambient[m, k, c], w_diffuse[m, k, c], w_specular[m, k, c]
            ra, rd, rs = _TERM + (3 + c) * _BLOCK, _TERM + (6 + c) * _BLOCK, _TERM + (9 + c) * _BLOCK
            if sums == 3:
                for j in range(_BLOCK):
                    here = mat[j] == m
                    rows[ra + j] += select(here, rows[_GA + j] * wa, zero)
                    rows[rd + j] += select(here, rows[_GD + j] * wd, zero)
                    rows[rs + j] += select(here, rows[_GS + j] * ws, zero)
            elif sums == 2:
                for j in range(_BLOCK):
                    here = mat[j] == m
                    rows[ra + j] += select(here, rows[_GA + j] * wa + rows[_GD + j] * wd, zero)
                    rows[rs + j] += select(here, rows[_GS + j] * ws, zero)
            else:
                for j in range(_BLOCK):
                    here = mat[j] == m
                    rows[ra + j] += select(here, rows[_GA + j] * wa + rows[_GD + j] * wd + rows[_GS + j] * ws,
                                           zero)


@_jit
def _add_light_uniform(wa0: float, wa1: float, wa2: float, wd0: float, wd1: float, wd2: float, ws0: float,
                       ws1: float, ws2: float, rows: np.ndarray) -> None:  # pragma: no cover (numba)
    """`_add_light` with one sum for a block of one material, given its weights for the light (R, G, B each).

    One loop for the three channels, no selects: the same sums. (Numbers: an array is passed as about ten.)
    """
    prefer_vector_width(512)
    no_inline()
    r0, r1, r2 = _TERM + 3 * _BLOCK, _TERM + 4 * _BLOCK, _TERM + 5 * _BLOCK
    for j in range(_BLOCK):
        ga, gd, gs = rows[_GA + j], rows[_GD + j], rows[_GS + j]
        rows[r0 + j] += ga * wa0 + gd * wd0 + gs * ws0
        rows[r1 + j] += ga * wa1 + gd * wd1 + gs * ws1
        rows[r2 + j] += ga * wa2 + gd * wd2 + gs * ws2


@numba.njit(inline="always", fastmath=_FASTMATH, error_model="numpy")
def _clamp01(x: float) -> float:
    """Return ``x`` clamped to [0, 1], in ``x``'s type."""
    zero, one = like(x, 0), like(x, 1)
    return select(x < one, select(x > zero, x, zero), one)


@_jit
def _finish(count: int, rows: np.ndarray, clamp: bool, separate: bool, write_aovs: bool,
            sums: int) -> float:  # pragma: no cover (numba)
    """Sum the block's terms into its radiance, in the `_GA` rows (R, G, B: a light's factors are done with).

    The diffuse and specular terms are read from their rows where `_add_light` keeps them for ``sums``, from
    `_ZEROS` elsewhere (one formula, whichever rows are kept). Returns how many of the first ``count``
    samples' values are not finite (or have a term that is not, with ``write_aovs``).
    """
    prefer_vector_width(512)
    no_inline()
    zero, one = like(rows[0], 0), like(rows[0], 1)
    non_finite = zero
    for c in range(3):
        re, ra = _TERM + c * _BLOCK, _TERM + (3 + c) * _BLOCK
        rd = _TERM + (6 + c) * _BLOCK if sums == 3 else _ZEROS
        rs = _TERM + (9 + c) * _BLOCK if sums >= 2 else _ZEROS
        for j in range(_BLOCK):
            e, a, d, s = rows[re + j], rows[ra + j], rows[rd + j], rows[rs + j]
            lit = e + a + d
            total = lit + s
            radiance = select(clamp, select(separate, _clamp01(_clamp01(lit) + _clamp01(s)), _clamp01(total)),
                              total)
            rows[_GA + c * _BLOCK + j] = radiance
            terms_finite = math.isfinite(e) & math.isfinite(a) & math.isfinite(d) & math.isfinite(s)
            finite = math.isfinite(radiance) & (terms_finite | (not write_aovs))
            non_finite += select(finite | (j >= count), zero, one)
    return float(non_finite)


def _scratch(dtype: np.dtype) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scratch arrays for one kernel call on samples of ``dtype``: rows, material rows, the distinct ones.

    Allocated here: numba code that allocates compiles longer.
    """
    return np.empty(_ROWS * _BLOCK, dtype), np.empty(_BLOCK, np.int32), np.empty(_BLOCK, np.int32)


def _build(blinn: bool, directional: bool, point: bool, spot: bool) -> Callable[..., tuple[float, float, float]]:
    """Compile-on-first-call one variant of the kernel, with `shade_kernel`'s arguments after a range of blocks.

    ``blinn`` and the kinds are closure constants, which numba folds (and its on-disk cache keys on): the
    branches of absent light kinds and of the other specular model are pruned before compilation. The other
    flags are read at run time, outside the loops over samples or as selects inside them, so that they
    multiply neither the variants nor their compile time.
    """

    @numba.njit(nogil=True, cache=True, error_model="numpy")
    def kernel(first: int, last: int, points: np.ndarray, normals: np.ndarray, material_ids: np.ndarray,
               front_facing: np.ndarray, lights: np.ndarray, w_ambient: np.ndarray, w_diffuse: np.ndarray,
               w_specular: np.ndarray, emission: np.ndarray, global_ambient: np.ndarray, shininess: np.ndarray,
               eye: np.ndarray, view: np.ndarray, limits: np.ndarray, flags: np.ndarray, out: np.ndarray,
               aovs: np.ndarray, scratch: tuple[np.ndarray, np.ndarray, np.ndarray],
               ) -> tuple[float, float, float]:  # pragma: no cover (numba)
        local_viewer, two_sided = flags[_LOCAL_VIEWER] != 0, flags[_TWO_SIDED] != 0
        separate, clamp, write_aovs = flags[_SEPARATE] != 0, flags[_CLAMP] != 0, flags[_WRITE_AOVS] != 0
        n_samples = material_ids.shape[0]
        n_front = material_ids.dtype.type(w_ambient.shape[0] // 2)
        rows, mat, found = scratch
        sums = 3 if write_aovs else 2 if clamp and separate else 1
        refused = zero_attenuation = non_finite = 0.0
        for b in range(first, last):
            start = b * _BLOCK
            count = min(_BLOCK, n_samples - start)
            _prefetch_block(start + _AHEAD * _BLOCK, points, normals, material_ids, front_facing, out)
            _deinterleave(points, normals, start, count, rows)
            refused += _load_block(start, count, material_ids, front_facing, shininess, eye, view, limits, n_front,
                                   local_viewer, two_sided, rows, mat)
            distinct = _start_block(mat, found, emission, global_ambient, sums, rows)
            uniform = distinct == 1 and sums == 1
            for k in range(lights.shape[0]):  # lights[k], a view, would cost two atomic updates of its count
                if directional and lights[k, POSITIONAL] == 0:
                    if blinn:
                        _directional_blinn(rows, lights, k)
                    else:
                        _directional_phong(rows, lights, k)
                elif spot and lights[k, HAS_SPOT] != 0:
                    zero_attenuation += _spot_blinn(rows, lights, k) if blinn else _spot_phong(rows, lights, k)
                elif point:
                    zero_attenuation += _point_blinn(rows, lights, k) if blinn else _point_phong(rows, lights, k)
                if uniform:
                    m = found[0]
                    _add_light_uniform(w_ambient[m, k, 0], w_ambient[m, k, 1], w_ambient[m, k, 2],
                                       w_diffuse[m, k, 0], w_diffuse[m, k, 1], w_diffuse[m, k, 2],
                                       w_specular[m, k, 0], w_specular[m, k, 1], w_specular[m, k, 2], rows)
                else:
                    _add_light(mat, found, distinct, k, w_ambient, w_diffuse, w_specular, sums, rows)
            non_finite += _finish(count, rows, clamp, separate, write_aovs, sums)
            _interleave(rows, np.int64(_GA), 3 * start, count, out)  # an int64, as below: one compilation
            if write_aovs:
                for t in range(_TERMS):
                    _interleave(rows, _TERM + 3 * t * _BLOCK, 3 * (t * n_samples + start), count, aovs)
        return refused, zero_attenuation, non_finite

    return kernel


variant = functools.cache(_build)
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
        (n, 3) C-contiguous sample positions and normals (float32 or float64, the same dtype as ``out``).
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
        (n, 3) C-contiguous radiance, written.
    aovs
        (4, n, 3) C-contiguous per-term buffers in `AOV_NAMES` order, written when the ``write_aovs`` flag is
        set (else (4, 1, 3), untouched).

    Returns
    -------
    numpy.ndarray
        (3,) int64 counters, indices `REFUSED`, `ZERO_ATTENUATION`, `NON_FINITE`.
    """
    if not (out.flags.c_contiguous and aovs.flags.c_contiguous):  # written through flat views
        raise ValueError("shade_kernel: out and aovs must be C-contiguous")
    kernel = variant(bool(flags[_BLINN]), *light_kinds(lights))
    dtype = out.dtype
    info = np.finfo(dtype)
    limits = np.array([coordinate_limit(dtype), info.tiny, info.max], dtype)
    arguments = (points.reshape(-1), normals.reshape(-1), material_ids, front_facing, lights, w_ambient, w_diffuse,
                 w_specular, emission, global_ambient, shininess, eye, view, limits, flags, out.reshape(-1),
                 aovs.reshape(-1))
    n_blocks = (len(material_ids) + _BLOCK - 1) // _BLOCK
    runs = map_ranges(lambda first, last: kernel(first, last, *arguments, _scratch(dtype)), n_blocks)
    counters: np.ndarray = np.array(runs, dtype=np.int64).sum(axis=0)
    return counters
