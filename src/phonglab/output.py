"""Write a render's files: ``<name>.exr`` (scene-linear, unclamped) and ``<name>.png`` (display-encoded).

``<name>.exr`` holds the scene-linear, unclamped RGB premultiplied by the coverage ``A`` (over nothing; the
background colour is named by ``phonglab:background`` and composited under it on the way to the PNG), the AOV
layers asked for (``parts``: in a second part), the camera as OpenEXR's ``worldToCamera`` and ``worldToNDC``,
and its colour space: ``colorInteropID`` (the OCIO/OpenImageIO interop ID, e.g. ``lin_rec709_scene``) and
``chromaticities``.
``<name>.png`` holds the display-encoded code values, tagged by `phonglab.io.png.write_png` from its encoding
(``cICP`` and the classic chunks). Both carry the same provenance under keys of one namespace
(`phonglab.metadata.METADATA_KEYS`: ``phonglab:version``, ``phonglab:scene_sha256``…); the PNG adds how
it was displayed.
The two files are renamed into place together, after both are complete, or not at all. The PNG is made (display
transform, quantisation, encoding) in a second thread while the EXR is written: OpenEXR, numpy and zlib
release the GIL, so the two overlap.

`write_display` makes the PNG again from an EXR (`read_radiance`: its space from its tags), through the same
code path (`display_png`): a render's float32 EXR displayed with the render's output settings gives the
render's PNG byte for byte. (A half-float EXR holds rounded radiance, so its PNG can differ by a code.)
The PNG of an OpenColorIO display is tagged with the colour space of the display/view (`png_tag`).
"""

from __future__ import annotations

import contextvars
import dataclasses
import json
import os
import warnings
from collections.abc import Callable, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import OpenEXR
from numpy.typing import NDArray

from . import __version__
from .display import quantize, to_display
from .display.composite import background_attribute, read_picture
from .display.transforms import output_colour_space
from .geometry.camera import exr_world_to_camera, exr_world_to_ndc
from .io.atomic import atomic_files, scratch_file
from .io.exr import with_string_values, write_exr
from .io.png import DISPLAY_TAGS, encode_png, write_png_bytes
from .metadata import display_metadata, metadata, metadata_of
from .scene.load import OutputSettings, Scene
from .spaces import WorkingSpace, working_space

if TYPE_CHECKING:  # the renderer (numba) loads with the first render, not for re-displaying an EXR
    from types import TracebackType

    from .render import RenderResult

__all__ = ["DATA_LAYERS", "OutputEncoder", "Radiance", "display_png", "encode_outputs", "output_paths", "png_bytes",
           "png_tag", "provenance", "read_radiance", "write_display", "write_outputs"]

DATA_LAYERS = ("N", "P", "Z")
"""AOV layers that hold data, not colour: stored as float32 even in a half-float EXR."""


def provenance(scene: Scene) -> dict[str, str]:
    """The metadata describing how a picture of ``scene`` was made (namespaced keys)."""
    settings = scene.render
    return metadata(
        version=__version__,
        scene=scene.source.name if scene.source is not None else "<dict>",
        scene_sha256=scene.sha256,
        model=settings.model_name,
        model_flags=json.dumps(settings.model.flags, sort_keys=True),
        samples_per_pixel=str(settings.samples**2),
        working_space=working_space(settings.colour_space).name,
        mode=settings.mode,
    )


def output_paths(scene: Scene, outdir: Path) -> tuple[Path, Path]:
    """The EXR and PNG paths a render of ``scene`` writes in ``outdir``."""
    return outdir / f"{scene.output.name}.exr", outdir / f"{scene.output.name}.png"


def write_outputs(scene: Scene, result: RenderResult, outdir: str | Path) -> tuple[Path, Path]:
    """Write ``result`` as EXR (with its AOV layers) and PNG (through the scene's display transform).

    The PNG's default display is the GL look: exposure, clamp, sRGB.
    The EXR is in the working space (its ``colorInteropID`` and ``chromaticities`` say which); the display
    transform converts to the display's primaries (Bradford adaptation where the whites differ). Both files
    are written to temporary names and renamed into place together; if either fails, neither is, and an
    output folder this call created is removed again. The PNG is made in a second thread while this one
    writes the EXR. The files are the bytes `encode_outputs` returns.

    Returns the two paths. ``outdir`` is created if needed.
    """
    exr_path, png_path = output_paths(scene, Path(outdir))
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="phonglab-png") as threads:
        encoder = _Encoder(scene, result, threads)
        written = atomic_files(exr_path.parent, {exr_path.name: lambda tmp: encoder.write_exr(tmp, shown_as=exr_path),
                                                 png_path.name: lambda tmp: write_png_bytes(tmp, encoder.png.result())})
    return written[exr_path.name], written[png_path.name]


def encode_outputs(scene: Scene, result: RenderResult) -> tuple[bytes, bytes]:
    """The bytes of the EXR and the PNG `write_outputs` writes for ``result``, without writing them anywhere.

    (The EXR library writes to a path: the EXR goes through a scratch file, `phonglab.io.atomic.scratch_file`,
    neither fsynced nor kept.) The PNG is made in a second thread while this one encodes the EXR.

    Returns
    -------
    tuple of bytes
        The EXR file and the PNG file.
    """
    with OutputEncoder() as encoder:
        exr, png = encoder.submit(scene, result)
        return exr.result(), png.result()


class OutputEncoder:
    """Encodes renders' files as `encode_outputs` does, the EXRs on one thread of the encoder, the PNGs on another.

    `submit` returns the two files' futures at once (each thread makes its files in the order submitted), so
    that the caller can go on (shade the next render) meanwhile; both are made in the caller's `contextvars`
    context of the moment they were submitted.

    Outputs of one render (the same `RenderResult`) whose float EXRs would differ in nothing but string
    attribute values of the same length (the ``phonglab:scene_sha256`` of an exposure sweep, say) get the EXR
    encoded first with those values replaced (`phonglab.io.exr.with_string_values`): the same bytes, without
    compressing the pixels again. (A half-float EXR is encoded for each output: the warning about values
    clamped to the half range is each one's own.) Their PNGs display one picture of the render over its
    background. The encoder holds every EXR it encoded and every such picture, and their renders, until it
    is dropped (a batch keeps one per render group).

    A context manager: leaving it waits for the PNGs submitted.
    """

    def __init__(self) -> None:
        self._encoded: list[tuple[RenderResult, dict[str, Any], bytes]] = []  # on the EXR thread
        self._pictures: dict[int, tuple[RenderResult, NDArray[np.float32]]] = {}  # on the PNG thread
        self._exr_thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="phonglab-exr")
        self._png_thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="phonglab-png")

    def __enter__(self) -> OutputEncoder:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        self._exr_thread.shutdown(wait=True)
        self._png_thread.shutdown(wait=True)

    def submit(self, scene: Scene, result: RenderResult) -> tuple[Future[bytes], Future[bytes]]:
        """The future EXR and PNG files of ``result`` (a render of ``scene``), as `encode_outputs` makes them.

        Raises
        ------
        InputError
            For an OpenColorIO display or view that is unknown, before any work (`png_tag`).
        """
        encoder = _Encoder(scene, result, self._png_thread, self._picture)
        return self._exr_thread.submit(contextvars.copy_context().run, self._exr, encoder), encoder.png

    def _exr(self, encoder: _Encoder) -> bytes:
        """The EXR file of ``encoder``'s render: an earlier one of the render's, its strings changed, or encoded."""
        arguments = encoder.exr_arguments()
        reused = self._reused(encoder.result, arguments)
        return reused if reused is not None else self._encoded_afresh(encoder, encoder.result, arguments)

    def _picture(self, result: RenderResult) -> NDArray[np.float32]:
        """``result.over_background()``, made once per render (on the PNG thread)."""
        kept = self._pictures.get(id(result))
        if kept is None:
            picture = result.over_background()
            picture.setflags(write=False)  # shown again for the render's other outputs
            kept = self._pictures[id(result)] = (result, picture)
        return kept[1]

    def _reused(self, result: RenderResult, arguments: dict[str, Any]) -> bytes | None:
        """An earlier EXR of ``result`` with its string values changed to ``arguments``'; None if there is none."""
        for earlier_result, earlier, data in self._encoded:
            changes = _string_changes(earlier, arguments) if earlier_result is result else None
            if changes is not None:
                return with_string_values(data, changes)
        return None

    def _encoded_afresh(self, encoder: _Encoder, result: RenderResult, arguments: dict[str, Any]) -> bytes:
        """Encode the EXR (through a scratch file); keep a float one for reuse."""
        with scratch_file(".exr") as tmp:
            encoder.write_exr(tmp, arguments, shown_as=f"{encoder.scene.output.name}.exr")
            data = tmp.read_bytes()
        if not arguments["half"]:
            self._encoded.append((result, arguments, data))
        return data


def _string_changes(earlier: Mapping[str, Any], arguments: Mapping[str, Any]) -> dict[str, str] | None:
    """The attribute values that differ between two `write_exr` argument sets differing in nothing else.

    None where anything else differs (settings, pixels, matrices, attribute names or their order), or where a
    new value's length in UTF-8 bytes differs from the old one's.
    """
    if list(earlier) != list(arguments) or not all(_same(earlier[key], arguments[key]) for key in earlier
                                                   if key != "attributes"):
        return None
    old, new = earlier["attributes"], arguments["attributes"]
    if list(old) != list(new):
        return None
    changes = {key: value for key, value in new.items() if value != old[key]}
    if not all(isinstance(value, str) and len(value.encode()) == len(old[key].encode())
               for key, value in changes.items()):
        return None
    return changes


def _same(a: object, b: object) -> bool:
    """Whether two `write_exr` arguments are equal: arrays element by element, containers member by member."""
    if a is b:
        return True
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype == b.dtype
                and a.shape == b.shape and bool(np.array_equal(a, b)))
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return list(a) == list(b) and all(_same(a[key], b[key]) for key in a)
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(map(_same, a, b))
    return type(a) is type(b) and a == b


class _Encoder:
    """A render's two files: `write_exr` writes the EXR to a path; `png`, the PNG's future bytes, made on ``threads``.

    The PNG is submitted on creation, after the colour tag is checked (an unknown OpenColorIO display or view
    is rejected before any work), in the creating thread's `contextvars` context; ``picture`` gives the
    picture it displays, the render over its background (default `RenderResult.over_background`).
    """

    def __init__(self, scene: Scene, result: RenderResult, threads: ThreadPoolExecutor,
                 picture: Callable[[RenderResult], NDArray[np.float32]] | None = None) -> None:
        self.scene = scene
        self.result = result
        self.attributes = provenance(scene)
        self.space = working_space(scene.render.colour_space)
        tag = png_tag(scene.output)
        shown = picture if picture is not None else type(result).over_background
        self.png: Future[bytes] = threads.submit(contextvars.copy_context().run, self._make_png, shown, tag)

    def _make_png(self, picture: Callable[[RenderResult], NDArray[np.float32]], tag: str | None) -> bytes:
        return _display_png(picture(self.result), self.space, self.scene.output, self.attributes, tag)

    def exr_arguments(self) -> dict[str, Any]:
        """The keyword arguments of `phonglab.io.exr.write_exr` for the EXR (all but the path)."""
        from .render import AOV_LAYERS  # loaded already: ``result`` is a render's

        scene, result, settings = self.scene, self.result, self.scene.output
        layers = {"A": (result.alpha, None),
                  **{name: (np.asarray(array), AOV_LAYERS[name]) for name, array in result.aovs.items()}}
        matrices = {"worldToCamera": exr_world_to_camera(scene.camera),
                    "worldToNDC": exr_world_to_ndc(scene.camera, scene.render.width, scene.render.height)}
        return {"rgb": result.rgb, "half": settings.exr_half, "compression": settings.exr_compression,
                "chromaticities": self.space.chromaticities, "interop_id": self.space.interop_id,
                "attributes": {**self.attributes, **background_attribute(result.background)},
                "matrices": matrices, "layers": layers, "float_layers": DATA_LAYERS,
                "parts": settings.aov_layout == "parts"}

    def write_exr(self, path: Path, arguments: Mapping[str, Any] | None = None, *,
                  shown_as: str | os.PathLike[str]) -> None:
        """Write the EXR to ``path`` (`phonglab.io.exr.write_exr` of ``arguments``, default `exr_arguments`).

        ``path`` stands in for the file ``shown_as`` (which a warning names). OpenEXR's threads compress.
        """
        _compress_in_parallel()
        write_exr(path, **(arguments if arguments is not None else self.exr_arguments()), shown_as=shown_as)


def _compress_in_parallel() -> None:
    """Give OpenEXR a thread per CPU this process may use, unless a thread count was set already.

    Its threads compress the scanline blocks in parallel (ZIP: 0.21 s → 0.16 s for a 1080p render on two
    cores); the file's bytes do not change.
    """
    if OpenEXR.global_thread_count() == 0:
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
        OpenEXR.set_global_thread_count(cpus or 1)


def display_code_values(rgb: np.ndarray, settings: OutputSettings, space: WorkingSpace) -> np.ndarray:
    """(H, W, 3) scene-linear RGB in ``space`` → PNG code values (uint8/uint16).

    Through the display transform, encoding, optional seeded dither and quantisation that ``settings`` name.
    """
    encoded = to_display(rgb, settings.display, ev=settings.exposure, working_space=space,
                         encoding=settings.encoding, **dict(settings.display_options))
    return quantize(encoded, settings.png_bits, dither_seed=settings.dither_seed)


def png_tag(settings: OutputSettings) -> str | None:
    """What the PNG's colour chunks say (`phonglab.io.png.write_png`'s ``encoding``): an interop ID, or None.

    The encoding's display colour space, or for an OpenColorIO display (``aces``, ``ocio``) the colour space
    of its display/view. Where that space has no PNG tags (no interop ID in the config, or one without a
    ``cICP`` code), a `UserWarning` says so and the PNG gets no colour chunk: it is still valid, and
    decoders take it as sRGB.
    """
    name, interop_id = output_colour_space(settings.display, settings.encoding, **dict(settings.display_options))
    if interop_id in DISPLAY_TAGS:
        return interop_id
    warnings.warn(f"display {settings.display!r}: the PNG is written without colour tags: its colour space "
                  f"{name!r} ({f'interop ID {interop_id!r}' if interop_id else 'no interop ID'}) has no PNG "
                  "tags", stacklevel=2)
    return None


def display_png(rgb: NDArray[np.floating], space: WorkingSpace, settings: OutputSettings,
                attributes: Mapping[str, str]) -> bytes:
    """The PNG file of scene-linear ``rgb`` through the display path of ``settings``, as bytes.

    Parameters
    ----------
    rgb : numpy.ndarray, shape (H, W, 3)
        Scene-linear RGB in ``space``, finite.
    space : WorkingSpace
        Its working space.
    settings : OutputSettings
        Display, encoding, exposure, bits, dither seed and display options.
    attributes : mapping
        Provenance (``phonglab:<key>`` → value); the text chunks are these and the display metadata, in the
        vocabulary's order.

    Returns
    -------
    bytes
        The PNG: `display_code_values`, tagged by `png_tag`, encoded by `phonglab.io.png.encode_png`.
    """
    return _display_png(rgb, space, settings, attributes, png_tag(settings))


def _display_png(rgb: NDArray[np.floating], space: WorkingSpace, settings: OutputSettings,
                 attributes: Mapping[str, str], tag: str | None) -> bytes:
    """`display_png`, with the colour tag ``tag`` (`png_tag`) found already."""
    text = metadata(**metadata_of({**attributes, **display_metadata(settings.display, settings.encoding,
                                                                    settings.exposure)}))
    return encode_png(display_code_values(rgb, settings, space), text=text, encoding=tag)


def png_bytes(result: RenderResult) -> bytes:
    """The PNG `write_outputs` writes for ``result`` (a notebook's picture), as bytes.

    Through the display path of ``result.scene``'s output settings and working space, with its provenance;
    a result without a scene is shown with the default settings (clip, sRGB, 8 bits) in sRGB.
    """
    scene = result.scene
    settings = scene.output if scene is not None else OutputSettings()
    space = working_space(scene.render.colour_space if scene is not None else "sRGB")
    return display_png(result.over_background(), space, settings, provenance(scene) if scene is not None else {})


@dataclasses.dataclass(frozen=True)
class Radiance:
    """Scene-linear RGB read back from an EXR, with what its tags say.

    Attributes
    ----------
    rgb : numpy.ndarray, shape (H, W, 3), float32
        The picture, all finite: the R, G, B channels, composited over the ``phonglab:background`` colour
        where the file has an ``A`` channel and that attribute (a render's premultiplied RGB,
        `phonglab.display.composite.exr_picture`).
    space : WorkingSpace
        The space its header names (`phonglab.spaces.space_of_header`).
    attribute : str or None
        The header attribute the space was read from (``colorInteropID``, ``chromaticities``…); None where it
        was assumed (linear Rec. 709).
    provenance : dict
        ``phonglab:<key>`` → value: the file's provenance in the vocabulary; for a file without phonglab's
        ``working_space`` key, the file's name, the space and the attribute it was read from instead.
    """

    rgb: NDArray[np.float32]
    space: WorkingSpace
    attribute: str | None
    provenance: dict[str, str]


def read_radiance(path: str | os.PathLike[str]) -> Radiance:
    """Read an EXR (phonglab's or another tool's) for display: RGB, working space from its tags, provenance.

    Raises
    ------
    ValueError
        If the file is missing, not an EXR, unreadable or truncated, lacks R/G/B (one line naming the file:
        `phonglab.io.exr.read_exr`), or holds NaN or infinite pixels (naming the file and counting them).
    """
    source = os.fspath(path)
    rgb, header, space, attribute = read_picture(source)
    values = metadata_of(header)
    values.pop("background", None)  # composited in already: a render's PNG does not name it either
    if "working_space" not in values:
        values.update(source=Path(source).name, working_space=space.name, working_space_from=attribute or "assumed")
    return Radiance(rgb, space, attribute, metadata(**values))


def write_display(radiance: Radiance, outdir: str | os.PathLike[str], settings: OutputSettings) -> Path:
    """Write ``OUTDIR/<settings.name>.png``: the PNG a render with ``settings`` makes, from read-back radiance.

    Parameters
    ----------
    radiance : Radiance
        From `read_radiance`.
    outdir : str or os.PathLike
        Output folder, created if needed (and removed again if this call created it and fails).
    settings : OutputSettings
        The output settings (``name``, ``display``, ``encoding``, ``exposure``, ``png_bits``, ``dither_seed``,
        ``display_options``); the EXR settings are not used.

    Returns
    -------
    pathlib.Path
        The PNG's path. The PNG holds the radiance's provenance and the display metadata; nothing is written
        when the display, view or an option is rejected.
    """
    name = f"{settings.name}.png"
    data = display_png(radiance.rgb, radiance.space, settings, radiance.provenance)  # raises before any write
    return atomic_files(Path(outdir), {name: lambda tmp: write_png_bytes(tmp, data)})[name]
