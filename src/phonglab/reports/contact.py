"""Contact sheets: labelled panels side by side, false-colour maps and their legends.

Everything here works on 8-bit sRGB code values (uint8 arrays of shape
(H, W, 3), row 0 at the top) and returns new arrays; writing is left to
:func:`phonglab.png.write_png`. Text is drawn with Pillow's built-in font.

Layout of :func:`contact_sheet` (all sizes in pixels): a margin of
:data:`PAD` around and between columns; each column is a label band of
:data:`LABEL_HEIGHT`, the panel image scaled up by the sheet's integer factor
(nearest neighbour, so that small renders stay readable) and, where the panel
has one, its legend below. A column is as wide as its scaled image or its
label text, whichever is wider; images are centred in their column.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BACKGROUND",
    "LABEL_HEIGHT",
    "LEGEND_HEIGHT",
    "PAD",
    "Panel",
    "channel_mask_image",
    "contact_sheet",
    "false_colour",
    "mask_legend",
    "overshoot_heatmap",
    "scale_factor",
    "scale_legend",
    "stops_legend",
]

#: Sheet background, 8-bit sRGB.
BACKGROUND = (32, 32, 32)
#: Label and legend text colour, 8-bit sRGB.
FOREGROUND = (235, 235, 235)
#: Margin around and between columns, pixels.
PAD = 8
#: Height of the label band above each panel, pixels.
LABEL_HEIGHT = 20
#: Height of a legend drawn by :func:`stops_legend` or :func:`mask_legend`, pixels.
LEGEND_HEIGHT = 44
#: Font size of labels and legends, pixels.
FONT_SIZE = 13

#: Weights of the grey an overshoot heatmap shows under the pixels that do not clip (Rec. 709 luma, on codes).
GREY_WEIGHTS = (0.2126, 0.7152, 0.0722)
#: That grey's share of the picture's luma.
DIMMED = 0.4
#: Colour-scale top of the overshoot heatmap: at least this many stops.
MIN_HEATMAP_STOPS = 1.0
#: Anchors of the false-colour ramp, 8-bit sRGB, from 0 to the top of the scale:
#: dark blue, blue, cyan, green, yellow, orange, red, magenta.
RAMP_ANCHORS = np.array(
    [
        (20, 30, 140), (40, 90, 230), (0, 200, 230), (40, 200, 60),
        (240, 230, 30), (250, 140, 20), (220, 30, 30), (230, 60, 230),
    ],
    dtype=np.float64,
)


@functools.cache
def _font():
    """Pillow's built-in scalable font at :data:`FONT_SIZE`."""
    from PIL import ImageFont

    return ImageFont.load_default(size=FONT_SIZE)


def _text_width(text: str) -> int:
    """Width in pixels of ``text`` in the label font."""
    left, _, right, _ = _font().getbbox(text)
    return int(math.ceil(right - min(left, 0)))


def _draw_text(image: NDArray[np.uint8], xy: tuple[int, int], text: str) -> NDArray[np.uint8]:
    """Return a copy of ``image`` with ``text`` drawn at ``xy`` (top-left, pixels)."""
    from PIL import Image, ImageDraw

    canvas = Image.fromarray(np.ascontiguousarray(image))
    ImageDraw.Draw(canvas).text(xy, text, fill=FOREGROUND, font=_font())
    return np.asarray(canvas, dtype=np.uint8).copy()


def false_colour(t: ArrayLike) -> NDArray[np.uint8]:
    """Map values in [0, 1] to the false-colour ramp (:data:`RAMP_ANCHORS`).

    Parameters
    ----------
    t : array_like, shape (...)
        Position on the scale; clipped to [0, 1].

    Returns
    -------
    numpy.ndarray, shape (..., 3), uint8
        8-bit sRGB colours, linearly interpolated between the anchors.
    """
    t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)
    positions = np.linspace(0.0, 1.0, len(RAMP_ANCHORS))
    channels = [np.interp(t, positions, RAMP_ANCHORS[:, c]) for c in range(3)]
    return np.floor(np.stack(channels, axis=-1) + 0.5).astype(np.uint8)


def overshoot_heatmap(
    stops: ArrayLike, base: ArrayLike, max_stops: float
) -> NDArray[np.uint8]:
    """False-colour overshoot over a dimmed grey copy of the picture.

    Parameters
    ----------
    stops : array_like, shape (H, W)
        Stops above 1.0 of each pixel's largest channel, ``log2(max(rgb))``;
        0 or less where nothing clips.
    base : array_like, shape (H, W, 3), uint8
        The picture (8-bit sRGB) shown, as 40 % grey of its luminance, where
        nothing clips.
    max_stops : float
        Top of the colour scale (stops); larger values get the top colour.

    Returns
    -------
    numpy.ndarray, shape (H, W, 3), uint8
        Clipped pixels coloured by ``stops / max_stops``, others dimmed grey.
    """
    stops = np.asarray(stops, dtype=np.float64)
    base = np.asarray(base, dtype=np.float64)
    grey = DIMMED * (base @ np.array(GREY_WEIGHTS))
    dimmed = np.repeat(np.floor(grey + 0.5)[..., np.newaxis], 3, axis=-1).astype(np.uint8)
    coloured = false_colour(stops / max(float(max_stops), 1e-12))
    return np.where((stops > 0.0)[..., np.newaxis], coloured, dimmed)


def channel_mask_image(over: ArrayLike) -> NDArray[np.uint8]:
    """Show which channels exceed 1.0: red, green and blue lit per channel.

    Parameters
    ----------
    over : array_like, shape (H, W, 3), bool
        Per-channel "value > 1" flags.

    Returns
    -------
    numpy.ndarray, shape (H, W, 3), uint8
        255 in each channel that clips, 0 elsewhere (white where all three do,
        yellow where red and green do, black where none does).
    """
    return np.where(np.asarray(over, dtype=bool), 255, 0).astype(np.uint8)


def _blank(height: int, width: int) -> NDArray[np.uint8]:
    """A ``(height, width, 3)`` image of the background colour."""
    image = np.empty((height, width, 3), dtype=np.uint8)
    image[...] = BACKGROUND
    return image


def stops_legend(width: int, max_stops: float) -> NDArray[np.uint8]:
    """Colour bar for :func:`overshoot_heatmap` with ticks in stops above 1.0.

    Parameters
    ----------
    width : int
        Legend width, pixels (at least 40).
    max_stops : float
        Value at the right end of the bar, stops.

    Returns
    -------
    numpy.ndarray, shape (LEGEND_HEIGHT, width, 3), uint8
        A 10-pixel bar, integer-stop tick labels and the caption
        "stops above 1.0".
    """
    return scale_legend(width, max_stops, "stops above 1.0")


def scale_legend(width: int, maximum: float, caption: str) -> NDArray[np.uint8]:
    """Colour bar for :func:`false_colour` of values in [0, ``maximum``], with integer ticks and a caption.

    Returns
    -------
    numpy.ndarray, shape (LEGEND_HEIGHT, max(width, 40), 3), uint8
    """
    width = max(int(width), 40)
    legend = _blank(LEGEND_HEIGHT, width)
    legend[2:12, :] = false_colour(np.linspace(0.0, 1.0, width))[np.newaxis]
    for tick in _stop_ticks(maximum, width):
        x = int(round(tick / maximum * (width - 1)))
        legend[12:15, max(x - 0, 0):x + 1] = FOREGROUND
        text = f"{tick:g}"
        left = min(max(x - _text_width(text) // 2, 0), width - _text_width(text))
        legend = _draw_text(legend, (left, 12), text)
    return _draw_text(legend, (0, 27), caption)


def _stop_ticks(max_stops: float, width: int) -> list[float]:
    """Integer stop ticks from 0 to ``max_stops``, thinned to fit ``width``."""
    top = int(math.floor(max_stops))
    step = max(1, math.ceil((top + 1) * 24 / max(width, 1)))
    return [float(s) for s in range(0, top + 1, step)]


def mask_legend(width: int) -> NDArray[np.uint8]:
    """Legend for :func:`channel_mask_image`: swatches R, G, B and the caption.

    Returns
    -------
    numpy.ndarray, shape (LEGEND_HEIGHT, max(width, 40), 3), uint8
    """
    width = max(int(width), 40)
    legend = _blank(LEGEND_HEIGHT, width)
    x = 0
    for name, colour in (("R", (255, 0, 0)), ("G", (0, 255, 0)), ("B", (0, 0, 255))):
        if x + 24 > width:
            break
        legend[2:12, x:x + 10] = colour
        legend = _draw_text(legend, (x + 12, 0), name)
        x += 28
    return _draw_text(legend, (0, 27), "channel > 1.0")


@dataclass(frozen=True)
class Panel:
    """One column of a contact sheet.

    Attributes
    ----------
    label : str
        Text in the band above the image.
    image : numpy.ndarray, shape (H, W, 3), uint8
        8-bit sRGB picture; all panels of a sheet share H and W.
    legend : callable, optional
        ``legend(width) -> (LEGEND_HEIGHT, width, 3) uint8``, drawn below.
    """

    label: str
    image: NDArray[np.uint8]
    legend: Callable[[int], NDArray[np.uint8]] | None = None


def scale_factor(height: int, width: int, min_size: int) -> int:
    """Integer upscale making the longer side of an image at least ``min_size``.

    Returns
    -------
    int
        ``max(1, ceil(min_size / max(height, width)))``.
    """
    return max(1, math.ceil(min_size / max(height, width, 1)))


def _column(panel: Panel, scale: int, legend_rows: int) -> NDArray[np.uint8]:
    """Render one column: label band, scaled image, legend (or blank)."""
    image = np.repeat(np.repeat(panel.image, scale, axis=0), scale, axis=1)
    height, width = image.shape[:2]
    col_width = max(width, _text_width(panel.label))
    column = _blank(LABEL_HEIGHT + height + legend_rows, col_width)
    left = (col_width - width) // 2
    column[LABEL_HEIGHT:LABEL_HEIGHT + height, left:left + width] = image
    column = _draw_text(column, (0, 2), panel.label)
    if panel.legend is not None:
        legend = panel.legend(col_width)[:, :col_width]
        top = LABEL_HEIGHT + height + PAD
        column[top:top + legend.shape[0], :legend.shape[1]] = legend
    return column


def contact_sheet(panels: Sequence[Panel], *, min_size: int = 192) -> NDArray[np.uint8]:
    """Lay labelled panels side by side on one 8-bit sRGB image.

    Parameters
    ----------
    panels : sequence of Panel
        Columns, left to right; their images must share one (H, W).
    min_size : int, optional
        The images are scaled up by :func:`scale_factor` so that their longer
        side is at least this many pixels. Default 192.

    Returns
    -------
    numpy.ndarray, shape (H', W', 3), uint8
        ``H' = 2 PAD + LABEL_HEIGHT + s H`` plus ``PAD + LEGEND_HEIGHT`` when
        any panel has a legend; ``W' = PAD + sum(column width + PAD)``.

    Raises
    ------
    ValueError
        If there are no panels, or their images differ in shape or are not
        (H, W, 3) uint8.
    """
    if not panels:
        raise ValueError("a contact sheet needs at least one panel")
    shapes = {np.asarray(p.image).shape for p in panels}
    dtypes = {np.asarray(p.image).dtype for p in panels}
    shape = next(iter(shapes))
    if len(shapes) != 1 or len(shape) != 3 or shape[-1] != 3 or dtypes != {np.dtype(np.uint8)}:
        raise ValueError(
            f"contact sheet panels must be uint8 (H, W, 3) of one shape, got {sorted(shapes)}"
        )
    scale = scale_factor(shape[0], shape[1], min_size)
    legend_rows = PAD + LEGEND_HEIGHT if any(p.legend is not None for p in panels) else 0
    columns = [_column(p, scale, legend_rows) for p in panels]
    height = 2 * PAD + columns[0].shape[0]
    width = PAD + sum(c.shape[1] + PAD for c in columns)
    sheet = _blank(height, width)
    x = PAD
    for column in columns:
        sheet[PAD:PAD + column.shape[0], x:x + column.shape[1]] = column
        x += column.shape[1] + PAD
    return sheet
