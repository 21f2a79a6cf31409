"""Scene → picture: primary rays, G-buffer, shade(), supersampling.

In spectral mode the kernel is the same; only its per-(material, light, term) weights come from spectra,
integrated once per render.

The picture is the average of a pixel's n×n samples as the light model returns them: unclamped radiance for
``clamp = "none"`` (HDR), and for ``clamp = "final"`` each sample clamped to [0, 1] *before* averaging, as a GL
framebuffer with multisampling would. No shadows: the slide and GL models have none.

The render is **premultiplied over nothing**, as OpenEXR's RGBA convention has it: `RenderResult.rgb` is the sum
of the hit samples' radiance / n² (background samples add 0), `RenderResult.alpha` the coverage (the fraction
of samples that hit an object), and the per-term AOVs are premultiplied alike. The background colour
(``render.background``, clamped too when the model clamps) is left to the display path:
`RenderResult.over_background` composites ``rgb + (1 − alpha) · background``, which is the average of the
samples with background samples taking the background colour, i.e. what the PNG shows.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import numba
import numpy as np

from ._aside import cache_is_empty, start_aside
from ._memory import available_memory
from .display.composite import over
from .errors import SceneError
from .geometry._kernel import trace_packets
from .geometry.camera import Camera
from .geometry.trace import BandHits, GBuffer, Tracer
from .model.lights import AmbientLight
from .scene.load import Scene
from .shading import AOV_NAMES, ShadingWeights, shade
from .shading.supersample import sample_mean
from .spectra import spectral_weights

__all__ = ["AOV_LAYERS", "RenderResult", "TracedScene", "available_memory", "check_memory", "memory_needed", "render",
           "shade_scene", "trace_scene"]

AOV_LAYERS: dict[str, tuple[str, ...] | None] = {
    **{name: ("R", "G", "B") for name in AOV_NAMES},
    "N": ("X", "Y", "Z"), "P": ("X", "Y", "Z"), "Z": None, "clipped": ("Y",),
}
"""Layers of ``render(..., aovs=True)`` and their channel names (None: a single channel named after the layer,
kept for ``Z`` alone, the depth channel every compositor knows): the four terms, normal, position, depth and
the clip fraction (``clipped.Y``)."""

_TILE_ROWS = 32


_BYTES_PER_TRACED_SAMPLE = 30
"""Bytes per sample of a `TracedScene`: its hit mask, and a hit's float32 position and normal, object id, side."""
_BYTES_PER_PIXEL = 120
"""Bytes per pixel of the picture, its coverage and the display and file buffers made from them."""
_BYTES_PER_AOV_PIXEL = 160
"""Bytes per pixel of the AOV layers and their file buffers."""
_BYTES_PER_TILE_SAMPLE = 200
"""Bytes per sample of one band of rows in flight: its rays, G-buffer and shading arrays."""


def memory_needed(width: int, height: int, samples: int, *, aovs: bool = False, keep_samples: bool = False) -> int:
    """Estimate the peak memory of `render` and writing its result, in bytes.

    Parameters
    ----------
    width, height
        Picture size in pixels.
    samples
        n of the n × n samples per pixel.
    aovs, keep_samples
        As `render`'s.
    """
    pixels, per_pixel = width * height, samples * samples
    per_sample = _BYTES_PER_TRACED_SAMPLE + (12 if keep_samples else 0)  # kept: (H, W, S, 3) float32
    return (pixels * per_pixel * per_sample + pixels * (_BYTES_PER_PIXEL + (_BYTES_PER_AOV_PIXEL if aovs else 0))
            + min(height, _TILE_ROWS) * width * per_pixel * _BYTES_PER_TILE_SAMPLE)


def check_memory(scene: Scene, *, aovs: bool = False, keep_samples: bool = False) -> None:
    """Refuse a render whose `memory_needed` exceeds `available_memory`, before anything is allocated.

    Raises
    ------
    SceneError
        Keyed ``render``, naming width, height and samples, the estimate and what is available.
    """
    settings = scene.render
    needed = memory_needed(settings.width, settings.height, settings.samples, aovs=aovs, keep_samples=keep_samples)
    available = available_memory()
    if available is not None and needed > available:
        raise SceneError(f"width × height × samples² needs about {_gib(needed)} of memory, more than the "
                         f"{_gib(available)} available; lower render.width, render.height or render.samples",
                         key="render", source=scene.source.name if scene.source else None,
                         value={"width": settings.width, "height": settings.height, "samples": settings.samples})


def _gib(size: int) -> str:
    """``size`` bytes in GiB, as a message shows it."""
    return f"{size / 2**30:,.1f} GiB"


@dataclass
class RenderResult:
    """A rendered picture.

    Attributes
    ----------
    rgb
        (H, W, 3) float32 scene-linear radiance in the working space (1.0 = the slides' unit), premultiplied
        by coverage: the sum of the hit samples' radiance (clamped if the model clamps) / n², background
        samples adding 0. The EXR's ``R``, ``G``, ``B``.
    alpha
        (H, W) float32 coverage in [0, 1]: the fraction of the pixel's samples that hit an object. The EXR's
        ``A``.
    background
        (3,) float32 linear RGB the picture is composited over for display: ``render.background``, clamped to
        [0, 1] when the model clamps.
    aovs
        With ``aovs=True``: ``emission``, ``ambient``, ``diffuse``, ``specular`` (H, W, 3) sums of the
        unclamped terms of the hit samples / n² (premultiplied like ``rgb``); ``N`` (H, W, 3) mean unit world
        normal of the hit samples; ``P`` (H, W, 3) mean world position; ``Z`` (H, W) mean distance along the
        view axis, world units (inf where nothing is hit); ``clipped`` (H, W) fraction of the pixel's samples
        that hit an object whose unclamped colour exceeds 1 in any channel (premultiplied too).
    samples
        With ``keep_samples=True``: (H, W, S, 3) float32 unclamped per-sample radiance, background samples
        taking ``render.background`` (for the supersampling comparison).
    scene
        The scene rendered (its output settings make the notebook picture, `_repr_png_`).
    """

    rgb: np.ndarray
    alpha: np.ndarray
    background: np.ndarray
    aovs: dict[str, np.ndarray] = field(default_factory=dict)
    samples: np.ndarray | None = None
    scene: Scene | None = field(default=None, repr=False, compare=False)

    def over_background(self) -> np.ndarray:
        """(H, W, 3) float32: the picture as displayed, ``rgb`` composited over ``background``."""
        return over(self.rgb, self.alpha, self.background)

    def _repr_png_(self) -> bytes:
        """The render's PNG (`phonglab.output.png_bytes`: the scene's display path), for notebooks."""
        from .output import png_bytes

        return png_bytes(self)


@dataclass(frozen=True)
class _MaterialPairs:
    """The (front, back) material pairs the scene's objects use, for shade()'s material tables.

    ``front`` and ``back`` are equally long lists of `Material`; ``of_object`` (n_objects,) int32 maps each
    object to its pair (an object without a back material uses its front one on both sides).
    """

    front: list
    back: list
    of_object: np.ndarray
    weights: ShadingWeights | None

    @classmethod
    def of(cls, scene: Scene) -> _MaterialPairs:
        """The pairs of ``scene``, with the spectral weights of each (pair, light, term) in spectral mode."""
        materials = [m for _, m in scene.materials]
        keys = [(o.material_id, o.back_material_id if o.back_material_id >= 0 else o.material_id)
                for o in scene.objects]
        pairs = sorted(set(keys))
        index = {pair: i for i, pair in enumerate(pairs)}
        return cls([materials[f] for f, _ in pairs], [materials[b] for _, b in pairs],
                   np.array([index[k] for k in keys], dtype=np.int32), _spectral_weights(scene, pairs))


def _spectral_weights(scene: Scene, pairs: list[tuple[int, int]]) -> ShadingWeights | None:
    """Each (material pair, light, term) product spectrum integrated once to a working-space triple."""
    spectral = scene.spectral
    if spectral is None:
        return None
    shaded = [s for s in spectral.lights if not isinstance(s.light, AmbientLight)]
    ambient = [s for s in spectral.lights if isinstance(s.light, AmbientLight)]
    return spectral_weights(
        [spectral.materials[f] for f, _ in pairs], shaded, ambient, spectral.global_ambient,
        spectral.colorimetry, back_materials=[spectral.materials[b] for _, b in pairs],
    )


@dataclass(frozen=True, eq=False)
class _Band:
    """One band of rows of a `TracedScene`: its hit mask and the hit samples' geometry, as shade() reads it.

    ``mask`` (rows, W, S) bool; ``P``, ``N`` (k, 3) float32 world position and unit outward normal of the k hit
    samples (in the mask's C order); ``object_id`` (k,) int32; ``front_facing`` (k,) bool. ``buffer``: in
    `render`, the band buffer these are views of (`_BandTracer.release` reuses it once the band is shaded);
    None in a `TracedScene`, whose bands are views of its whole frame's arrays.
    """

    rows: slice
    mask: np.ndarray
    P: np.ndarray
    N: np.ndarray
    object_id: np.ndarray
    front_facing: np.ndarray
    buffer: BandHits | None = None


@dataclass(frozen=True, eq=False)
class TracedScene:
    """A scene's primary hits, traced once (`trace_scene`) and shaded any number of times (`shade_scene`).

    What it holds depends only on the camera, the objects' geometry (shapes, transforms, meshes) and
    ``render.width``, ``height`` and ``samples``: not on materials, lights, the light model or the background.

    Attributes
    ----------
    shape
        (height, width, n): the picture in pixels and n of its n × n samples per pixel.
    objects
        How many objects were traced (the object ids index a scene's ``objects``).
    alpha
        (H, W) float32 coverage, `RenderResult.alpha`.
    geometry
        With ``aovs=True``: the AOV layers made of geometry alone, ``N``, ``P`` and ``Z`` (see `RenderResult`);
        else empty.
    bands
        The traced bands of rows, top to bottom.
    """

    shape: tuple[int, int, int]
    objects: int
    alpha: np.ndarray
    geometry: dict[str, np.ndarray]
    bands: tuple[_Band, ...]


def trace_scene(scene: Scene, *, aovs: bool = False,
                progress: Callable[[int, int], None] | None = None) -> TracedScene:
    """Trace ``scene``'s primary rays once, for `shade_scene` to shade (``render`` is the two together).

    Parameters
    ----------
    scene
        A validated `Scene`; only its camera, objects and ``render.width``, ``height``, ``samples`` are used.
    aovs
        Also make the geometry AOV layers, so that `shade_scene` can return AOVs.
    progress
        Called as ``progress(rows_done, rows_total)`` after each band of rows.

    Raises
    ------
    SceneError
        If the picture cannot fit in the memory available (`check_memory`).
    """
    check_memory(scene, aovs=aovs)
    tracer = _BandTracer(scene, _empty_geometry(scene.render.height, scene.render.width) if aovs else {},
                         whole_frame=True)
    bands = []
    with tracer, ThreadPoolExecutor(numba.get_num_threads()) as pool:  # the kernels release the GIL
        for band in pool.map(tracer.band, tracer.tops):
            bands.append(band)
            if progress is not None:
                progress(band.rows.stop, tracer.height)
    settings = scene.render
    return TracedScene((settings.height, settings.width, settings.samples), len(scene.objects), tracer.alpha,
                       tracer.geometry, tuple(bands))


class _BandTracer:
    """A scene's primary rays traced a band of `_TILE_ROWS` rows at a time (`band`), from any thread.

    With ``whole_frame`` (a `TracedScene`, which keeps every band) the whole frame's hit arrays are allocated
    once: each band writes its rays' stretch, its hits filling the stretch's start, and the pages past them are
    never touched. Without (`render`, which shades each band as it is traced) each band is traced into a band
    buffer that `release` hands back once the band is shaded, for a later band: as many buffers as bands in
    flight, whose pages are faulted in once, not the whole frame's each render. A context manager: leaving it
    releases the tracer's Embree scene.

    Parameters
    ----------
    scene
        A validated `Scene`.
    geometry
        The ``N``, ``P`` and ``Z`` layers (`_empty_geometry`) that `band` fills, or empty for none.
    whole_frame
        Keep every band's hits (in one set of whole-frame arrays), or reuse band buffers.
    """

    def __init__(self, scene: Scene, geometry: dict[str, np.ndarray], *, whole_frame: bool) -> None:
        settings = scene.render
        self.camera = scene.camera
        self.width, self.height, self.n = settings.width, settings.height, settings.samples
        self.geometry = geometry
        self.tops = range(0, self.height, _TILE_ROWS)
        self.alpha = np.empty((self.height, self.width), np.float32)
        self._frame = self._hits(self.height) if whole_frame else None
        self._free: list[BandHits] = []  # band buffers released by `release`, without whole_frame
        self._tracer = Tracer(scene.objects)
        self._eye = np.asarray(scene.camera.position)
        self._view_axis = np.asarray(scene.camera.view_direction)

    def _hits(self, rows: int) -> BandHits:
        """Hit arrays for ``rows`` rows of samples (``alpha``: the whole frame's coverage, as a flat view)."""
        rays = rows * self.width * self.n * self.n
        return BandHits(np.empty(rays, bool), self.alpha.reshape(-1), np.empty((rays, 3), np.float32),
                        np.empty((rays, 3), np.float32), np.empty(rays, np.int32), np.empty(rays, bool))

    def release(self, band: _Band) -> None:
        """Hand back a shaded band's buffer for a later band to reuse (nothing for a whole-frame band)."""
        if band.buffer is not None:
            self._free.append(band.buffer)  # list.append and list.pop are atomic: any thread may call

    def __enter__(self) -> _BandTracer:
        return self

    def __exit__(self, *exception: object) -> None:
        self._tracer.close()

    def band(self, top: int) -> _Band:
        """Trace rows ``top … top + _TILE_ROWS − 1`` (fewer at the bottom): their `_Band`, views of the frame."""
        width, per_pixel = self.width, self.n * self.n
        rows = slice(top, min(top + _TILE_ROWS, self.height))
        count = rows.stop - top
        buffer = None
        if self._frame is not None:
            frame, first = self._frame, top * width * per_pixel
        else:
            try:
                buffer = self._free.pop()
            except IndexError:
                buffer = self._hits(min(_TILE_ROWS, self.height))
            frame, first = buffer, 0
        last = first + count * width * per_pixel
        out = BandHits(frame.mask[first:last], self.alpha.reshape(-1)[top * width:rows.stop * width],
                       frame.P[first:last], frame.N[first:last], frame.object_id[first:last],
                       frame.front_facing[first:last])
        k = self._tracer.trace_band(self.camera, width, self.height, self.n, top, count, out)
        if self.geometry:  # the geometry layers average float64 hits: traced again, as a GBuffer
            _fill_geometry(self.geometry, rows,
                           self._tracer.trace_camera(self.camera, width, self.height, self.n, top, count),
                           self._eye, self._view_axis)
        return _Band(rows, out.mask.reshape(count, width, per_pixel), out.P[:k], out.N[:k], out.object_id[:k],
                     out.front_facing[:k], buffer)


def _shade_band(scene: Scene, pairs: _MaterialPairs, towards_viewer: tuple[float, ...], band: _Band,
                with_terms: bool):
    """Return the model's radiance for the band's hit samples, and with ``with_terms`` the per-term buffers.

    ``towards_viewer``: `_towards_viewer` of the camera. The radiance is clamped if the model clamps, the terms
    never; (None, None) where nothing is hit.
    """
    if not len(band.P):
        return None, None
    result = shade(
        band.P,
        band.N,
        scene.lights,
        pairs.front,
        scene.render.model,
        eye=scene.camera.position,
        view_direction=towards_viewer,
        back_material=pairs.back,
        aovs=with_terms,
        material_ids=pairs.of_object.take(band.object_id),  # take: half the time of indexing
        front_facing=band.front_facing,
        weights=pairs.weights,
    )
    return result if with_terms else (result, None)


def shade_scene(
    scene: Scene,
    traced: TracedScene,
    *,
    aovs: bool = False,
    keep_samples: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> RenderResult:
    """Shade a `TracedScene` with ``scene``'s materials, lights, light model and background.

    Its bands are shaded by a pool of numba's thread count, one band per thread at a time, as `render` does.

    ``render(scene)`` is ``shade_scene(scene, trace_scene(scene))``, so shading one trace with scenes that
    differ only in materials, lights, light model or background gives each the pixels it gets rendered alone.

    Parameters
    ----------
    scene
        A validated `Scene` with the traced scene's camera, objects (their materials may differ) and size.
    traced
        From `trace_scene`, with ``aovs=True`` for ``aovs`` here.
    aovs, keep_samples
        As `render`'s.
    progress
        Called as ``progress(rows_done, rows_total)`` after each band of rows.

    Raises
    ------
    ValueError
        If ``traced`` is not of ``scene``'s size and object count, or has no geometry layers for ``aovs``.
    """
    settings = scene.render
    height, width, n = traced.shape
    if traced.shape != (settings.height, settings.width, settings.samples) or traced.objects != len(scene.objects):
        raise ValueError(f"the traced scene ({width}×{height}, {n}×{n} samples, {traced.objects} objects) is not "
                         f"this scene's ({settings.width}×{settings.height}, {settings.samples}×"
                         f"{settings.samples} samples, {len(scene.objects)} objects)")
    if aovs and not traced.geometry:
        raise ValueError("shade_scene(aovs=True) needs a scene traced with trace_scene(aovs=True)")
    geometry = {name: layer.copy() for name, layer in traced.geometry.items()}  # the trace is shaded again
    shader = _BandShader(scene, _empty_layers(height, width, geometry) if aovs else {}, keep_samples)

    def band(traced_band: _Band) -> _Band:
        numba.set_num_threads(1)  # this thread shades its own band alone: the bands are the parallelism
        shader.band(traced_band)
        return traced_band

    with ThreadPoolExecutor(numba.get_num_threads()) as pool:  # the kernels release the GIL
        for shaded in pool.map(band, traced.bands):
            if progress is not None:
                progress(shaded.rows.stop, height)
    return shader.result(traced.alpha)


class _BandShader:
    """Shades a scene's traced bands (`band`, from any thread, each band once) into one `RenderResult`.

    Parameters
    ----------
    scene
        A validated `Scene`.
    layers
        The `AOV_LAYERS` to fill (the shading ones zeroed, `_empty_layers`), or empty for none.
    keep_samples
        Also keep the unclamped per-sample radiance, as `render`'s.
    """

    def __init__(self, scene: Scene, layers: dict[str, np.ndarray], keep_samples: bool) -> None:
        settings = scene.render
        height, width, n = settings.height, settings.width, settings.samples
        self.scene = scene
        self.layers = layers
        self._pairs = _MaterialPairs.of(scene)
        self._towards_viewer = _towards_viewer(scene.camera)  # once, not per band
        self._background = np.asarray(settings.background, dtype=np.float32)
        self._rgb = np.empty((height, width, 3), np.float32)
        self._kept = np.empty((height, width, n * n, 3), np.float32) if keep_samples else None

    def band(self, band: _Band) -> None:
        """Shade ``band`` into its rows of the picture (and of the AOV layers and kept samples)."""
        radiance, terms = _shade_band(self.scene, self._pairs, self._towards_viewer, band,
                                      bool(self.layers) or self._kept is not None)
        sample_mean(band.mask, radiance, self._rgb[band.rows])
        if terms is None:
            return
        unclamped = np.empty(band.mask.shape + (3,), np.float32)
        unclamped[...] = self._background
        unclamped[band.mask] = sum(terms.values())
        if self._kept is not None:
            self._kept[band.rows] = unclamped
        if self.layers:
            _fill_shading(self.layers, band, terms, unclamped)

    def result(self, alpha: np.ndarray) -> RenderResult:
        """The `RenderResult` of the shaded bands, with the (H, W) coverage ``alpha``."""
        background = self._background
        shown = np.clip(background, 0.0, 1.0) if self.scene.render.model.clamp == "final" else background
        return RenderResult(self._rgb, alpha, shown, self.layers, self._kept, self.scene)


def render(
    scene: Scene,
    *,
    aovs: bool = False,
    keep_samples: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> RenderResult:
    """Render ``scene``: the pixels of ``shade_scene(scene, trace_scene(scene))``, made band by band.

    Each band of `_TILE_ROWS` rows is traced and then shaded by one thread of a pool of numba's thread count,
    so that tracing and shading overlap and no thread waits for the whole frame's trace; a shaded band's hit
    buffer is traced into again by a later band, so no whole-frame hit arrays are made. The shading kernel is
    loaded (or compiled) beside the first bands' tracing (`_load_shading`).

    Parameters
    ----------
    scene
        A validated `Scene`.
    aovs
        Also return the AOV layers (see `RenderResult`).
    keep_samples
        Also return the unclamped per-sample radiance, (H, W, S, 3).
    progress
        Called as ``progress(rows_done, height)`` after each band of rows is traced and shaded, top to bottom.
    """
    check_memory(scene, aovs=aovs, keep_samples=keep_samples)
    settings = scene.render
    geometry = _empty_geometry(settings.height, settings.width) if aovs else {}
    tracer = _BandTracer(scene, geometry, whole_frame=False)
    shader = _BandShader(scene, _empty_layers(settings.height, settings.width, geometry) if aovs else {},
                         keep_samples)
    threads = numba.get_num_threads()
    with tracer, ThreadPoolExecutor(1) as beside, ThreadPoolExecutor(threads) as pool:
        loaded = beside.submit(_load_shading, scene, aovs or keep_samples)

        def band(top: int) -> _Band | None:
            """Trace a band and shade it in this thread; a band traced before the kernel is loaded is returned."""
            traced = tracer.band(top)
            if not loaded.done():
                return traced
            numba.set_num_threads(1)  # this thread shades its own band alone: the bands are the parallelism
            shader.band(traced)
            tracer.release(traced)
            return None

        for top, unshaded in zip(tracer.tops, pool.map(band, tracer.tops), strict=True):
            if unshaded is not None:
                loaded.result()
                shader.band(unshaded)
                tracer.release(unshaded)
            if progress is not None:
                progress(min(top + _TILE_ROWS, settings.height), settings.height)
        loaded.result()
    return shader.result(tracer.alpha)


def _load_shading(scene: Scene, with_terms: bool) -> None:
    """Load the kernels `shade_scene` runs for ``scene`` from numba's cache (or compile them), on no samples.

    `render` runs this beside its first bands' tracing, so that loading the shading variant and the supersample
    mean (about a quarter of a second) or their first compilation overlaps the tracing instead of following it.
    Where numba's cache holds no tracer yet (a first run), the shading variant is compiled by a child process
    (`start_aside`) while this one compiles the tracer and then the supersample mean, and then loaded from the
    cache.
    """
    if not scene.objects:
        return
    first_run = cache_is_empty(trace_packets)
    aside = start_aside(_shade_nothing, replace(scene, objects=()), with_terms) if first_run else None
    sample_mean(np.zeros((1, 1, 1), bool), np.empty((0, 3), np.float32), np.empty((1, 1, 3), np.float32))
    if aside is not None:
        aside.wait()
    _shade_nothing(scene, with_terms)


def _towards_viewer(camera: Camera) -> tuple[float, float, float]:
    """The unit direction opposite to ``camera``'s view direction: shade()'s ``view_direction``."""
    x, y, z = (-float(c) for c in camera.view_direction)
    return x, y, z


def _shade_nothing(scene: Scene, with_terms: bool) -> None:
    """Call the shading variant for ``scene``'s lights and light model on no samples.

    The variant depends only on the light kinds, the light model and the dtype, so the scene's materials stand
    in for its material pairs, and its objects are not read.
    """
    camera = scene.camera
    nothing = np.empty((0, 3), np.float32)
    shade(nothing, nothing, scene.lights, [m for _, m in scene.materials], scene.render.model, eye=camera.position,
          view_direction=_towards_viewer(camera), aovs=with_terms,
          material_ids=np.empty(0, np.int32), front_facing=np.empty(0, bool))


def _empty_geometry(height: int, width: int) -> dict[str, np.ndarray]:
    layers = {name: np.zeros((height, width, 3), np.float32) for name in ("N", "P")}
    layers["Z"] = np.full((height, width), np.inf, np.float32)
    return layers


def _empty_layers(height: int, width: int, geometry: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The `AOV_LAYERS`, in their order: the shading layers zeroed, ``geometry``'s ``N``, ``P`` and ``Z``."""
    shading = {name: np.zeros((height, width, 3), np.float32) for name in AOV_NAMES}
    shading["clipped"] = np.zeros((height, width), np.float32)
    return {name: shading[name] if name in shading else geometry[name] for name in AOV_LAYERS}


def _fill_geometry(layers, rows: slice, gbuffer: GBuffer, eye, view_axis) -> None:
    """Average one band's per-sample geometry into the (H, W, …) ``N``, ``P`` and ``Z`` layers."""
    hit = gbuffer.mask
    count = hit.sum(axis=2)
    safe = np.maximum(count, 1)[..., None]
    normal = (gbuffer.N * hit[..., None]).sum(axis=2)
    length = np.linalg.norm(normal, axis=-1, keepdims=True)
    layers["N"][rows] = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
    layers["P"][rows] = (gbuffer.P * hit[..., None]).sum(axis=2) / safe
    depth = ((gbuffer.P - eye) @ view_axis) * hit
    layers["Z"][rows] = np.where(count > 0, depth.sum(axis=2) / np.maximum(count, 1), np.inf)


def _fill_shading(layers, band: _Band, terms, unclamped) -> None:
    """Average one band's per-sample terms and clip flags into the (H, W, …) term and ``clipped`` layers."""
    hit = band.mask
    for name in AOV_NAMES:
        full = np.zeros(hit.shape + (3,), np.float32)
        full[hit] = terms[name]
        layers[name][band.rows] = full.mean(axis=2)
    layers["clipped"][band.rows] = ((unclamped > 1.0).any(axis=-1) & hit).mean(axis=2)
