"""Compositing a premultiplied render over its background colour, the first step of the display path.

A render's RGB is premultiplied by coverage and "over nothing" (OpenEXR's RGBA convention, see
`phonglab.render`); the scene's background colour is composited under it before the display transform, so
the PNG shows what the picture would be with the background rendered in. A render's EXR names that colour in
its ``phonglab:background`` attribute (`BACKGROUND_KEY`) and holds the coverage as its ``A`` channel; an EXR
read back composites the same way (`exr_picture`), so a picture re-displayed from its EXR is the rendered one.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..io.exr import read_exr
from ..metadata import metadata
from ..spaces import WorkingSpace, space_of_header
from ._arrays import require_finite

__all__ = ["BACKGROUND_KEY", "background_attribute", "exr_picture", "over", "read_picture"]

BACKGROUND_KEY = next(iter(metadata(background="")))
"""The EXR attribute naming the background colour: ``phonglab:background``."""


def over(rgb: ArrayLike, alpha: ArrayLike, background: ArrayLike) -> NDArray[np.float32]:
    """Premultiplied RGB composited over a constant colour: ``rgb + (1 − alpha) · background``.

    Parameters
    ----------
    rgb
        (…, 3) premultiplied linear RGB.
    alpha
        (…) coverage in [0, 1], the shape of ``rgb`` without its last axis.
    background
        (3,) linear RGB in the space of ``rgb``.

    Returns
    -------
    numpy.ndarray
        (…, 3) float32, computed in float32 (the same bytes from a render and from its float32 EXR).
    """
    alpha = np.asarray(alpha, dtype=np.float32)[..., np.newaxis]
    return np.asarray(rgb, dtype=np.float32) + (np.float32(1.0) - alpha) * np.asarray(background, np.float32)


def background_attribute(background: ArrayLike) -> dict[str, str]:
    """``{BACKGROUND_KEY: "[r, g, b]"}``: the colour as JSON, exact for float32 values."""
    return metadata(background=json.dumps([float(c) for c in np.asarray(background, np.float32)]))


def exr_picture(rgb: ArrayLike, header: Mapping[str, object],
                layers: Mapping[str, tuple[ArrayLike, object]]) -> NDArray[np.float32]:
    """The picture an EXR shows: its RGB over the background its header names, where it has an ``A`` channel.

    Parameters
    ----------
    rgb
        (H, W, 3) the EXR's ``R``, ``G``, ``B``.
    header
        Its header attributes; ``phonglab:background`` a JSON list of three numbers.
    layers
        Its other channels as `phonglab.io.exr.read_exr` returns them (``"A"`` → ((H, W, 1) array, None)).

    Returns
    -------
    numpy.ndarray
        (H, W, 3) float32: composited with `over`, or ``rgb`` itself for an EXR without ``A`` or without a
        background colour (another tool's file, whose RGB is the picture).

    Raises
    ------
    InputError
        Keyed ``phonglab:background`` if that attribute is not a list of three finite numbers.
    """
    rgb = np.asarray(rgb, dtype=np.float32)
    if "A" not in layers or BACKGROUND_KEY not in header:
        return rgb
    text = header[BACKGROUND_KEY]
    try:
        background = np.asarray(json.loads(str(text)), dtype=np.float64)
    except (ValueError, TypeError):
        background = np.asarray(np.nan)
    if background.shape != (3,) or not np.isfinite(background).all():
        raise InputError("must be a JSON list of three finite numbers", key=BACKGROUND_KEY, value=text)
    alpha = np.asarray(layers["A"][0])[..., 0]
    return over(rgb, alpha, background)


def read_picture(path: str | os.PathLike[str]) -> tuple[NDArray[np.float32], dict, WorkingSpace, str | None]:
    """Read an EXR (phonglab's or another tool's) as the picture the display path starts from.

    Parameters
    ----------
    path : str or os.PathLike
        An EXR with ``R``, ``G``, ``B`` channels.

    Returns
    -------
    rgb : numpy.ndarray, shape (H, W, 3), float32
        The picture, all finite, composited over ``phonglab:background`` where the file is a premultiplied
        render (`exr_picture`).
    header : dict
        The header attributes (`phonglab.io.exr.read_exr`).
    space : WorkingSpace
        The space the header names (`phonglab.spaces.space_of_header`).
    attribute : str or None
        The attribute the space was read from; ``None`` where it was assumed.

    Raises
    ------
    ValueError
        If the file cannot be read as an RGB EXR, or holds NaN or infinite pixels (one line naming the file).
    """
    source = os.fspath(path)
    rgb, header, layers = read_exr(source)
    require_finite(rgb, source)
    try:
        picture = exr_picture(rgb, header, layers)
    except InputError as error:
        raise error.within(source=source) from None
    space, attribute = space_of_header(header)
    return picture, header, space, attribute
