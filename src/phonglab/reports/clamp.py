"""What clamping to [0, 1] does to a picture: figures, a contact sheet and a mask EXR.

:func:`compare_clamp` measures an unclamped render against the ``clip``
display (the slides' / OpenGL look) and a tone-mapped display (default the
hue-preserving ``reinhard``) and returns a JSON-ready report;
:func:`supersampling_difference` measures clamp-then-average against
average-then-clamp over per-pixel samples; :func:`write_compare` writes
``report.json``, ``report.md``, ``contact.png``, ``clipped.exr`` and ``report.html`` into a
folder, each atomically, after every figure has been computed (bad input
writes nothing).

Definitions (all on the *display-linear* values: the render after the
exposure, converted to the display encoding's primaries, i.e. exactly what
``clip`` clamps; with the defaults that is the render itself):

- a pixel *clips* when any channel is > 1.0; per-channel fractions count the
  pixels whose R (G, B) is > 1.0;
- *overshoot* of a pixel is ``max(R, G, B) - 1``, 0 where it does not clip;
  its maximum and 99th percentile are over all pixels (linear interpolation),
  and *stops* are ``log2(max(R, G, B))`` above 1.0;
- clamping a channel x to [0, 1] changes it by ``-max(x - 1, 0) + max(-x, 0)``,
  so the luminance change has two parts, reported apart (they have opposite
  signs, and a net figure hides either): *luminance removed above 1* is
  ``sum Y(max(x - 1, 0)) / sum Y(x)``, what the clamp to 1.0 throws away, and
  *luminance added below 0* is ``sum Y(max(-x, 0)) / sum Y(x)``, what raising
  negative (out-of-gamut) channels to 0 adds; Y uses the luminance weights of
  the encoding's primaries (their entry in :mod:`phonglab.spaces`; Rec. 709 for
  sRGB), and both are 0 where ``sum Y(x)`` is not positive;
- *hue shift* is CIE ΔE2000 between the ``clip`` display and the chosen
  display: both encoded images are decoded to display-linear RGB, converted to
  XYZ with the primaries' matrix and to CIE L*a*b* (relative to their white,
  D65) with colour-science. ΔE2000 counts lightness and chroma changes as well
  as hue; ``mean_clipped`` restricts the mean to the pixels that clip, where
  the two displays differ by more than tone. ``hue_preserving`` says whether
  the chosen display keeps every pixel's R:G:B
  (:data:`phonglab.display.HUE_PRESERVING_DISPLAYS`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import spaces
from ..display import (
    HUE_PRESERVING_DISPLAYS,
    decode,
    display_clip,
    display_linear,
    encode,
    get_encoding,
    quantize,
    to_display,
)
from ..display.composite import read_picture
from ..io.atomic import atomic_files
from ..io.exr import write_exr
from ..io.png import write_png
from ..metadata import display_metadata, metadata
from . import contact
from .difference import delta_e2000_linear
from .html import report_html

__all__ = [
    "CHANNELS",
    "compare_clamp",
    "contact_image",
    "delta_e2000",
    "figure_rows",
    "format_report_md",
    "read_render",
    "report_notes",
    "setting_rows",
    "supersampling_difference",
    "write_compare",
]

CHANNELS = ("R", "G", "B")


def _non_finite_message(name: str, array: NDArray) -> str | None:
    """Describe the NaN / infinite pixels of an (..., 3) array, or ``None`` if there are none."""
    nan = np.isnan(array).any(axis=-1)
    inf = np.isinf(array).any(axis=-1)
    bad = int(np.count_nonzero(nan | inf))
    if not bad:
        return None
    return (
        f"{name} has {bad} pixel{'s' if bad != 1 else ''} with NaN or infinite values "
        f"({int(np.count_nonzero(nan))} NaN, {int(np.count_nonzero(inf))} infinite)"
    )


def _check_array(values: ArrayLike, name: str, ndim: int, shape_text: str) -> NDArray[np.float64]:
    """Return ``values`` as float64 of ``ndim`` dimensions with 3 channels, all finite."""
    array = np.asarray(values)
    if array.ndim != ndim or array.shape[-1] != 3 or 0 in array.shape:
        raise ValueError(f"{name} must have shape {shape_text}, got {array.shape}")
    if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
        raise TypeError(f"{name} must be a numeric array, got dtype {array.dtype}")
    array = array.astype(np.float64)
    message = _non_finite_message(name, array)
    if message:
        raise ValueError(message)
    return array


def delta_e2000(
    encoded_a: ArrayLike, encoded_b: ArrayLike, encoding: str = "srgb"
) -> NDArray[np.float64]:
    """CIE ΔE2000 between two display-encoded images of the same encoding.

    Parameters
    ----------
    encoded_a, encoded_b : array_like, shape (..., 3)
        Encoded values in [0, 1] (for example two displays of one render).
    encoding : str, optional
        Their encoding (:data:`phonglab.display.ENCODINGS`), used to decode to
        display-linear RGB and for the primaries of the XYZ conversion.
        Default ``"srgb"``.

    Returns
    -------
    numpy.ndarray, shape (...)
        ΔE2000 per pixel (CIE L*a*b* relative to the encoding's white, D65).
    """
    space = get_encoding(encoding).space
    return delta_e2000_linear(decode(encoded_a, encoding), decode(encoded_b, encoding), space)


def _fractions(over: NDArray[np.bool_]) -> dict[str, object]:
    """Counts and fractions of clipping pixels, overall and per channel."""
    pixels = over.shape[0] * over.shape[1]
    any_over = over.any(axis=-1)
    per_count = {c: int(np.count_nonzero(over[..., i])) for i, c in enumerate(CHANNELS)}
    return {
        "pixels": int(np.count_nonzero(any_over)),
        "fraction_any": float(np.count_nonzero(any_over) / pixels),
        "pixels_per_channel": per_count,
        "fraction_per_channel": {c: n / pixels for c, n in per_count.items()},
    }


def _overshoot(linear: NDArray[np.float64]) -> dict[str, float]:
    """Overshoot above 1.0 of each pixel's largest channel: max and 99th percentile."""
    peak = linear.max(axis=-1)
    over = np.maximum(peak - 1.0, 0.0)
    top = float(peak.max())
    return {
        "max": float(over.max()),
        "p99": float(np.percentile(over, 99.0)),
        "max_stops": float(np.log2(top)) if top > 1.0 else 0.0,
    }


def _luminance_change(linear: NDArray[np.float64], weights: NDArray[np.float64]) -> dict[str, float]:
    """Shares of the total luminance the clamp removes above 1.0 and adds raising channels below 0 to 0."""
    total = float(np.sum(linear @ weights))
    if not total > 0.0:
        return {"luminance_removed_above_1": 0.0, "luminance_added_below_0": 0.0}
    return {
        "luminance_removed_above_1": float(np.sum(np.maximum(linear - 1.0, 0.0) @ weights)) / total,
        "luminance_added_below_0": float(np.sum(np.maximum(-linear, 0.0) @ weights)) / total,
    }


def _json_value(value: object) -> object:
    """A JSON-serialisable form of a setting (paths as str, numpy scalars as Python)."""
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def compare_clamp(
    rgb: ArrayLike,
    display: str = "reinhard",
    *,
    ev: float = 0.0,
    working_space: str | spaces.WorkingSpace = spaces.DEFAULT_WORKING_SPACE,
    encoding: str = "srgb",
    **display_params: object,
) -> dict[str, object]:
    """Measure what clamping to [0, 1] does to an unclamped render.

    Parameters
    ----------
    rgb : array_like, shape (H, W, 3)
        Scene-linear render in ``working_space``, unclamped, 1.0 = unit intensity.
    display : str, optional
        The display shown beside ``clip`` and used for the hue shift; a key of
        :data:`phonglab.display.DISPLAYS`. Default ``"reinhard"``
        (hue-preserving).
    ev : float, optional
        Exposure in stops, applied before everything. Default 0.
    working_space, encoding : str, optional
        As :func:`phonglab.display.display_clip`.
    **display_params
        Passed to the chosen display (``white``, ``ocio_config``...).

    Returns
    -------
    dict
        JSON-ready report with keys ``image`` (height, width, pixels),
        ``clipped`` (pixels, fraction_any, pixels_per_channel,
        fraction_per_channel), ``overshoot`` (max, p99, max_stops; linear
        units above 1.0), ``luminance_removed_above_1`` and
        ``luminance_added_below_0`` (fractions of the total luminance),
        ``hue_shift`` (reference, display, hue_preserving, delta_e2000 with
        mean, p95, max, mean_clipped) and ``settings``. See the module
        docstring for the definitions.

    Raises
    ------
    ValueError
        If ``rgb`` is not (H, W, 3) or holds NaN/infinite pixels (the message
        gives their count), or a display, encoding or working space is unknown.
    """
    image = _check_array(rgb, "rgb", 3, "(H, W, 3)")
    linear = np.asarray(
        display_linear(image, ev, working_space=working_space, encoding=encoding), dtype=np.float64
    )
    enc = get_encoding(encoding)
    weights = enc.space.luminance_weights
    common = {"ev": ev, "working_space": working_space, "encoding": encoding}
    clipped = display_clip(image, **common)
    shown = to_display(image, display, **common, **display_params)
    delta = delta_e2000(clipped, shown, encoding)
    clips = (linear > 1.0).any(axis=-1)
    height, width = image.shape[:2]
    return {
        "image": {"height": height, "width": width, "pixels": height * width},
        "clipped": _fractions(linear > 1.0),
        "overshoot": _overshoot(linear),
        **_luminance_change(linear, weights),
        "hue_shift": {
            "reference": "clip",
            "display": display,
            "hue_preserving": display in HUE_PRESERVING_DISPLAYS,
            "delta_e2000": {
                "mean": float(delta.mean()),
                "p95": float(np.percentile(delta, 95.0)),
                "max": float(delta.max()),
                "mean_clipped": float(delta[clips].mean()) if clips.any() else 0.0,
            },
        },
        "settings": {
            "display": display,
            "ev": float(ev),
            "working_space": spaces.working_space(working_space, key="working_space").name,
            "encoding": enc.name,
            "luminance_weights": [float(w) for w in weights],
            "display_params": {k: _json_value(v) for k, v in display_params.items()},
        },
    }


def supersampling_difference(
    samples: ArrayLike,
    *,
    ev: float = 0.0,
    working_space: str | spaces.WorkingSpace = spaces.DEFAULT_WORKING_SPACE,
    encoding: str = "srgb",
    atol: float = 0.0,
) -> dict[str, object]:
    """Clamp each sample then average, against average then clamp.

    Parameters
    ----------
    samples : array_like, shape (H, W, S, 3)
        S scene-linear samples per pixel (for example a supersampled render
        before the box filter).
    ev : float, optional
        Exposure in stops. Default 0.
    working_space, encoding : str, optional
        As :func:`phonglab.display.display_linear`; the clamp is on the
        display-linear values.
    atol : float, optional
        A pixel "differs" where any channel's absolute difference exceeds this.
        Default 0 (any difference).

    Returns
    -------
    dict
        ``samples`` (S), ``max_abs`` and ``mean_abs`` (absolute difference of
        the two linear results, over all pixels and channels),
        ``pixels_differing``, ``fraction_pixels_differing`` and
        ``max_abs_8bit`` (largest difference after sRGB-style encoding, in
        8-bit code values).

    Raises
    ------
    ValueError
        If ``samples`` is not (H, W, S, 3) or holds NaN/infinite samples.
    """
    values = _check_array(samples, "samples", 4, "(H, W, S, 3)")
    linear = np.asarray(
        display_linear(values, ev, working_space=working_space, encoding=encoding),
        dtype=np.float64,
    )
    clamp_first = np.clip(linear, 0.0, 1.0).mean(axis=2)
    average_first = np.clip(linear.mean(axis=2), 0.0, 1.0)
    diff = np.abs(clamp_first - average_first)
    differing = (diff > atol).any(axis=-1)
    codes = np.abs(encode(clamp_first, encoding) - encode(average_first, encoding)) * 255.0
    return {
        "samples": int(values.shape[2]),
        "max_abs": float(diff.max()),
        "mean_abs": float(diff.mean()),
        "pixels_differing": int(np.count_nonzero(differing)),
        "fraction_pixels_differing": float(differing.mean()),
        "max_abs_8bit": float(codes.max()),
        "atol": float(atol),
    }


def _heatmap_top(stops: NDArray[np.float64]) -> float:
    """Top of the heatmap scale: the largest stop rounded up, at least 1."""
    return max(contact.MIN_HEATMAP_STOPS, float(math.ceil(float(stops.max()))))


def _stops(linear: NDArray[np.float64]) -> NDArray[np.float64]:
    """``log2`` of each pixel's largest channel above 1.0, 0 where it does not clip."""
    peak = linear.max(axis=-1)
    return np.where(peak > 1.0, np.log2(np.maximum(peak, 1.0)), 0.0)


def contact_image(
    rgb: ArrayLike,
    display: str = "reinhard",
    *,
    ev: float = 0.0,
    working_space: str | spaces.WorkingSpace = spaces.DEFAULT_WORKING_SPACE,
    min_size: int = 192,
    **display_params: object,
) -> NDArray[np.uint8]:
    """The contact sheet: clip | display | overshoot heatmap | clip mask, labelled.

    Always 8-bit sRGB (the PNG it goes into is sRGB-tagged): the panels use the
    ``srgb`` encoding whatever the report's encoding.

    Parameters
    ----------
    rgb : array_like, shape (H, W, 3)
        Scene-linear render, finite.
    display : str, optional
        The second panel's display. Default ``"reinhard"``.
    ev, working_space, **display_params
        As :func:`compare_clamp`.
    min_size : int, optional
        Panels are scaled up (integer factor) to at least this size. Default 192.

    Returns
    -------
    numpy.ndarray, shape (H', W', 3), uint8
        See :func:`phonglab.contact.contact_sheet` for the layout.
    """
    image = _check_array(rgb, "rgb", 3, "(H, W, 3)")
    common = {"ev": ev, "working_space": working_space, "encoding": "srgb"}
    linear = np.asarray(display_linear(image, ev, working_space=working_space), dtype=np.float64)
    clip_codes = quantize(display_clip(image, **common), 8)
    shown_codes = quantize(to_display(image, display, **common, **display_params), 8)
    stops = _stops(linear)
    top = _heatmap_top(stops)
    panels = [
        contact.Panel("clip", clip_codes),
        contact.Panel(display, shown_codes),
        contact.Panel(
            "overshoot", contact.overshoot_heatmap(stops, clip_codes, top),
            lambda width: contact.stops_legend(width, top),
        ),
        contact.Panel("clip mask", contact.channel_mask_image(linear > 1.0), contact.mask_legend),
    ]
    return contact.contact_sheet(panels, min_size=min_size)


def _percent(fraction: float) -> str:
    """Format a fraction as a percentage with 2 decimals."""
    return f"{100.0 * fraction:.2f} %"


def figure_rows(report: Mapping[str, object]) -> list[tuple[str, str]]:
    """The figures of a :func:`compare_clamp` report (optionally with ``supersampling``) as (name, value) text.

    The one wording and rounding of the figures, shared by ``report.md`` and ``report.html``.
    """
    image, clipped = report["image"], report["clipped"]
    over, hue = report["overshoot"], report["hue_shift"]
    delta = hue["delta_e2000"]
    rows = [
        ("image", f"{image['width']} × {image['height']} pixels"),
        ("pixels with any channel > 1.0", f"{clipped['pixels']} ({_percent(clipped['fraction_any'])})"),
        *(
            (f"pixels with {c} > 1.0",
             f"{clipped['pixels_per_channel'][c]} ({_percent(clipped['fraction_per_channel'][c])})")
            for c in CHANNELS
        ),
        ("maximum overshoot above 1.0 (linear)", f"{over['max']:.4g} ({over['max_stops']:.3g} stops)"),
        ("99th-percentile overshoot (linear, all pixels)", f"{over['p99']:.4g}"),
        ("luminance removed by clamping channels above 1.0", _percent(report["luminance_removed_above_1"])),
        ("luminance added by raising channels below 0 to 0", _percent(report["luminance_added_below_0"])),
        (
            f"ΔE2000 clip vs {hue['display']}: mean / 95th percentile / max",
            f"{delta['mean']:.3g} / {delta['p95']:.3g} / {delta['max']:.3g}",
        ),
        (f"ΔE2000 clip vs {hue['display']}: mean over clipped pixels", f"{delta['mean_clipped']:.3g}"),
    ]
    supersampling = report.get("supersampling")
    if supersampling:
        rows += [
            (f"supersampling ({supersampling['samples']} samples): clamp-then-average vs "
             "average-then-clamp, max / mean abs", f"{supersampling['max_abs']:.4g} / {supersampling['mean_abs']:.4g}"),
            ("supersampling: pixels that differ",
             f"{supersampling['pixels_differing']} ({_percent(supersampling['fraction_pixels_differing'])})"),
            ("supersampling: max difference in 8-bit codes", f"{supersampling['max_abs_8bit']:.3g}"),
        ]
    return rows


def setting_rows(report: Mapping[str, object]) -> list[tuple[str, str]]:
    """The settings of a :func:`compare_clamp` report as (key, value) text."""
    return [(key, _setting_text(value)) for key, value in report["settings"].items()]


def report_notes(report: Mapping[str, object]) -> list[str]:
    """The sentences under the tables: what overshoot and ΔE2000 mean, and a non-hue-preserving display."""
    hue = report["hue_shift"]
    notes = ["Overshoot is each pixel's largest channel minus 1.0 after the exposure, in the "
             "display's linear primaries; ΔE2000 includes lightness and chroma as well as hue."]
    if not hue["hue_preserving"]:
        notes.append(f"Note: {hue['display']!r} is not hue-preserving, so ΔE2000 mixes its own hue changes in.")
    return notes


def format_report_md(report: Mapping[str, object]) -> str:
    """Render a :func:`compare_clamp` report (optionally with ``supersampling``) as Markdown.

    Returns
    -------
    str
        A title, a table of the figures, a table of the settings and the notes.
    """
    lines = ["# What clamping to [0, 1] does", "", "| figure | value |", "| --- | --- |"]
    lines += [f"| {name} | {value} |" for name, value in figure_rows(report)]
    lines += ["", "## Settings", "", "| setting | value |", "| --- | --- |"]
    lines += [f"| {key} | {cell} |" for key, cell in ((k, v.replace("|", "\\|")) for k, v in setting_rows(report))]
    return "\n".join([*lines, "", *report_notes(report)]) + "\n"


def _setting_text(value: object) -> str:
    """One setting as text (a table cell)."""
    if isinstance(value, Mapping):
        return ", ".join(f"{k}={v}" for k, v in value.items()) or "none"
    if isinstance(value, (list, tuple)):
        return ", ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in value)
    return str(value)


def _clipped_layers(linear: NDArray[np.float64]) -> dict[str, tuple[NDArray, tuple[str, ...] | None]]:
    """The ``mask.Y``, ``overshoot`` (R, G, B) and ``stops.Y`` layers of ``clipped.exr``.

    No bare channels other than R, G, B, A and Z: compositors (Blender's) drop them.
    """
    return {
        "mask": ((linear > 1.0).any(axis=-1).astype(np.uint32), ("Y",)),
        "overshoot": (np.maximum(linear - 1.0, 0.0).astype(np.float32), CHANNELS),
        "stops": (_stops(linear).astype(np.float32), ("Y",)),
    }


def write_compare(
    outdir: str | os.PathLike[str],
    rgb: ArrayLike,
    display: str = "reinhard",
    *,
    ev: float = 0.0,
    working_space: str | spaces.WorkingSpace = spaces.DEFAULT_WORKING_SPACE,
    encoding: str = "srgb",
    samples: ArrayLike | None = None,
    provenance: Mapping[str, str] | None = None,
    **display_params: object,
) -> dict[str, Path]:
    """Compute the clamp report and write it, with the contact sheet and mask EXR.

    Parameters
    ----------
    outdir : str or os.PathLike
        Output folder; created (with parents) if missing, and removed again if writing fails.
    rgb : array_like, shape (H, W, 3)
        Scene-linear render, unclamped.
    display : str, optional
        Display compared with ``clip``. Default ``"reinhard"``.
    ev, working_space, encoding, **display_params
        As :func:`compare_clamp`.
    samples : array_like, shape (H, W, S, 3), optional
        Per-pixel samples of the same render; adds
        :func:`supersampling_difference` as ``report["supersampling"]``.
    provenance : mapping of str to str, optional
        Added to ``report["settings"]["provenance"]`` and to the EXR and PNG
        metadata (source file, scene, version...).

    Returns
    -------
    dict of str to pathlib.Path
        ``{"report.json": ..., "report.md": ..., "contact.png": ...,
        "clipped.exr": ..., "report.html": ...}`` (the page: `phonglab.reports.html`).

    Raises
    ------
    ValueError
        As :func:`compare_clamp`; nothing is written then (every figure and image is computed first, and
        the five files are renamed into place only once all of them are written).

    Notes
    -----
    ``clipped.exr`` holds the display-linear image as ``R``, ``G``, ``B``, tagged
    as the encoding's primaries (their entry in :mod:`phonglab.spaces`:
    chromaticities and colour-space name), ``mask`` (UINT, 1 where any channel
    > 1.0), ``overshoot.R/G/B`` (``max(value - 1, 0)``) and ``stops`` (``log2``
    of the largest channel above 1.0, else 0).
    """
    report = compare_clamp(rgb, display, ev=ev, working_space=working_space,
                           encoding=encoding, **display_params)
    if samples is not None:
        report["supersampling"] = supersampling_difference(
            samples, ev=ev, working_space=working_space, encoding=encoding
        )
    provenance = dict(provenance or {})
    if provenance:
        report["settings"]["provenance"] = provenance
    sheet = contact_image(rgb, display, ev=ev, working_space=working_space, **display_params)
    linear = np.asarray(display_linear(np.asarray(rgb, dtype=np.float64), ev,
                                       working_space=working_space, encoding=encoding))
    report_json = json.dumps(report, indent=2, allow_nan=False) + "\n"
    report_md = format_report_md(report)
    page = report_html(report, rgb, figures=figure_rows(report), settings=setting_rows(report),
                       notes=report_notes(report), working_space=working_space, **display_params)
    linear_space = get_encoding(encoding).space
    return atomic_files(outdir, {
        "report.json": lambda tmp: tmp.write_text(report_json, encoding="utf-8"),
        "report.md": lambda tmp: tmp.write_text(report_md, encoding="utf-8"),
        "contact.png": lambda tmp: write_png(tmp, sheet, text={**provenance, **metadata(display=display)}),
        "clipped.exr": lambda tmp: write_exr(
            tmp, linear.astype(np.float32), chromaticities=linear_space.chromaticities,
            interop_id=linear_space.interop_id, layers=_clipped_layers(linear),
            attributes={**provenance, **display_metadata(display, encoding, ev),
                        **metadata(working_space=linear_space.name)}),
        "report.html": lambda tmp: tmp.write_text(page, encoding="utf-8"),
    })


def read_render(path: str | os.PathLike[str]) -> tuple[NDArray[np.float32], str, str | None]:
    """Read a render EXR for :func:`write_compare`: its RGB, its working space and where that came from.

    Parameters
    ----------
    path : str or os.PathLike
        An EXR with ``R``, ``G``, ``B`` channels (phonglab's or another tool's).

    Returns
    -------
    rgb : numpy.ndarray, shape (H, W, 3), float32
        The picture, all finite: a render's premultiplied RGB composited over its ``phonglab:background``
        (`phonglab.display.composite.exr_picture`), another tool's RGB as it is.
    working_space : str
        The canonical name (:data:`phonglab.spaces.WORKING_SPACES`) of the space the header names
        (`phonglab.spaces.space_of_header`: ``colorInteropID``, else ``chromaticities``, else phonglab's own
        key); ``"sRGB"`` where none does.
    attribute : str or None
        The header attribute the space was read from; ``None`` where it was assumed.

    Raises
    ------
    ValueError
        If the file is missing or not an EXR, lacks R/G/B (from
        :func:`phonglab.io.exr.read_exr`), or holds NaN/infinite pixels (the
        message names the file and counts them).
    """
    rgb, _header, space, attribute = read_picture(path)
    return rgb, space.name, attribute
