"""``report.html``: the clamp report as one self-contained page (no network; it opens from disk).

The page (template ``report.html`` next to this module) embeds

- the render's display-linear RGB at 0 EV, Rec. 709 primaries (the working space converted here, with
  `phonglab.display.display_linear`), as little-endian float32 in base64: float32, not half floats, so
  that the probe shows the EXR's values and the page counts exactly the pixels ``report.json`` counts;
- the chosen display as 8-bit sRGB PNGs rendered by phonglab (`phonglab.display.to_display`, then
  `phonglab.display.quantize`) at the report's exposure and :data:`LADDER_STOPS` whole stops either side
  (any display, OpenColorIO's included, without re-implementing it in JavaScript; between and beyond
  those the page shows the nearest, and says so);
- the report's figures and settings in the wording of ``report.md`` (`clamp.figure_rows`), and the
  constants the page's display math shares with phonglab.

In the page, the ``clip`` side is computed from the linear data at any exposure of the slider
(:data:`EV_RANGE` stops either side, steps of :data:`EV_STEP`): ``2**ev``, clamp to [0, 1], the sRGB
curve, ``floor(255 v + 0.5)``, the same code values as ``phonglab display --display clip``. The clip mask
and the overshoot heatmap (as in ``contact.png``) are overlays computed there too; the pixel probe shows
linear RGB, whether it clips and its luminance. The page is sRGB whatever the report's encoding, as
``contact.png`` is. State can be given in the URL hash (wipe: the share of the width shown as clip):
``report.html#ev=1&wipe=1&overlay=mask&probe=10,20&zoom=2``.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Mapping, Sequence
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike

from .. import spaces
from ..display import display_linear, get_encoding, quantize, to_display
from ..display.encodings import SRGB_LINEAR_THRESHOLD
from ..io.png import encode_png
from . import contact

__all__ = ["EV_RANGE", "EV_STEP", "LADDER_STOPS", "report_html"]

#: The chosen display is rendered at the report's exposure and this many whole stops below and above
#: (each step costs about 0.7 s on a 960 x 540 render: the display and its PNG).
LADDER_STOPS = 2
#: The page's exposure slider: this many stops below and above the report's exposure, in steps of EV_STEP.
EV_RANGE = 4
EV_STEP = 0.5
#: The page's encoding (its canvas is sRGB).
PAGE_ENCODING = "srgb"


def _template() -> str:
    """The page's HTML, with ``{{name}}`` placeholders."""
    return resources.files(__package__).joinpath("report.html").read_text(encoding="utf-8")


def _linear_base64(rgb: ArrayLike, working_space: str | spaces.WorkingSpace) -> str:
    """(H, W, 3) scene-linear RGB → display-linear Rec. 709 RGB at 0 EV as base64 little-endian float32."""
    linear = display_linear(np.asarray(rgb, dtype=np.float64), 0.0, working_space=working_space,
                            encoding=PAGE_ENCODING)
    largest = float(np.finfo(np.float32).max)  # a matrix can take float32's largest beyond it
    return base64.b64encode(np.clip(linear, -largest, largest).astype("<f4").tobytes()).decode("ascii")


def _ladder(rgb: ArrayLike, display: str, ev: float, working_space: str | spaces.WorkingSpace,
            display_params: Mapping[str, object]) -> list[dict[str, object]]:
    """The chosen display at ``ev + k`` EV, ``|k| <= LADDER_STOPS``: ``{"ev", "src"}`` with a PNG ``data:`` URI."""
    image = np.asarray(rgb, dtype=np.float64)  # float64: a few stops up cannot overflow
    steps = []
    for k in range(-LADDER_STOPS, LADDER_STOPS + 1):
        encoded = to_display(image, display, ev=ev + k, working_space=working_space, encoding=PAGE_ENCODING,
                             **display_params)
        png = encode_png(quantize(encoded, 8), encoding=PAGE_ENCODING)
        steps.append({"ev": ev + k, "src": "data:image/png;base64," + base64.b64encode(png).decode("ascii")})
    return steps


def _rows(rows: Sequence[tuple[str, str]]) -> str:
    """Table rows of (name, value) text, escaped."""
    return "".join(f"<tr><td>{html.escape(name)}</td><td>{html.escape(value)}</td></tr>" for name, value in rows)


def _script_json(value: object) -> str:
    """JSON that can stand inside a ``<script>`` element (no ``</`` in it)."""
    return json.dumps(value, allow_nan=False, separators=(",", ":")).replace("</", "<\\/")


def report_html(
    report: Mapping[str, object],
    rgb: ArrayLike,
    *,
    figures: Sequence[tuple[str, str]],
    settings: Sequence[tuple[str, str]],
    notes: Sequence[str],
    working_space: str | spaces.WorkingSpace = spaces.DEFAULT_WORKING_SPACE,
    **display_params: object,
) -> str:
    """The text of ``report.html`` for a clamp report and the render it measured.

    Parameters
    ----------
    report : mapping
        A `phonglab.reports.clamp.compare_clamp` report; its ``settings`` give the display and exposure.
    rgb : array_like, shape (H, W, 3)
        The scene-linear render it measured (in ``working_space``), finite.
    figures, settings : sequence of (str, str)
        The report's figures and settings as table text (`clamp.figure_rows`, `clamp.setting_rows`).
    notes : sequence of str
        Sentences shown under the tables (`clamp.report_notes`).
    working_space : str or phonglab.spaces.WorkingSpace, optional
        The space of ``rgb``. Default ``"sRGB"``.
    **display_params
        Passed to the chosen display, as for the report.

    Returns
    -------
    str
        The whole page (HTML5, UTF-8).
    """
    display, ev = report["settings"]["display"], float(report["settings"]["ev"])
    height, width = np.shape(rgb)[:2]
    data = {
        "width": width, "height": height, "ev": ev, "display": display,
        "evRange": [ev - EV_RANGE, ev + EV_RANGE], "evStep": EV_STEP,
        "hdr": _linear_base64(rgb, working_space),
        "ladder": _ladder(rgb, display, ev, working_space, display_params),
        "srgbThreshold": SRGB_LINEAR_THRESHOLD,
        "lumWeights": [float(w) for w in get_encoding(PAGE_ENCODING).space.luminance_weights],
        "ramp": contact.RAMP_ANCHORS.tolist(), "greyWeights": list(contact.GREY_WEIGHTS),
        "dimmed": contact.DIMMED, "minHeatmapStops": contact.MIN_HEATMAP_STOPS,
    }
    fields = {
        "title": html.escape(f"phonglab compare: clip vs {display}"),
        "ev": html.escape(f"{ev:g}"),
        "figures": _rows(figures),
        "settings": _rows(settings),
        "notes": "".join(f"<p>{html.escape(note)}</p>" for note in notes),
        "data": _script_json(data),
    }
    page = _template()
    for name, text in fields.items():
        page = page.replace("{{" + name + "}}", text)
    return page
