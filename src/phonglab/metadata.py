"""The one metadata vocabulary: the keys phonglab writes into EXR attributes and PNG text chunks.

Every key is written as ``phonglab:<key>`` (one namespace, so readers such as imageio that merge a file's
metadata with their own keys cannot confuse them), in EXR and PNG alike. Standard attributes
(``chromaticities``, ``colorInteropID``, PNG ``cICP``) are written by the format modules, not here.
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ["METADATA_KEYS", "display_metadata", "metadata", "metadata_of"]

METADATA_KEYS: dict[str, str] = {
    "version": "phonglab version that wrote the file",
    "scene": "scene file name, or <dict> for a scene built in Python",
    "scene_sha256": "SHA-256 of the canonical scene dict",
    "model": "light-model preset (slides or opengl)",
    "model_flags": "the light model's flags as JSON",
    "samples_per_pixel": "samples averaged per pixel",
    "working_space": "canonical name of the RGB working space",
    "mode": "rgb or spectral",
    "background": "linear RGB (JSON list) a render's premultiplied RGB is composited over for display (EXR only)",
    "display": "display transform of a display-encoded file",
    "encoding": "display encoding of a display-encoded file",
    "exposure_ev": "exposure applied before the display transform, in stops",
    "source": "the file a report was made from",
    "working_space_from": "the attribute of that file its working space was read from, or assumed",
}
"""The metadata vocabulary: key (written as ``phonglab:<key>`` in EXR attributes and PNG text) → meaning."""


def metadata(**values: str) -> dict[str, str]:
    """``{"phonglab:<key>": value}`` for keys of `METADATA_KEYS`, in its order (an unknown key is an error).

    The one order makes a PNG's text chunks the same however the values were gathered.
    """
    unknown = set(values) - set(METADATA_KEYS)
    if unknown:
        raise KeyError(f"not in the metadata vocabulary: {', '.join(sorted(unknown))}")
    return {f"phonglab:{key}": values[key] for key in METADATA_KEYS if key in values}


def metadata_of(attributes: Mapping[str, object]) -> dict[str, str]:
    """The values of the vocabulary's keys among a file's attributes (EXR header, PNG text): ``{key: value}``.

    ``phonglab:<key>`` attributes whose key is not in `METADATA_KEYS` (a newer phonglab's), and the others, are
    left out.
    """
    found = {name.removeprefix("phonglab:"): value for name, value in attributes.items()
             if name.startswith("phonglab:") and isinstance(value, str)}
    return {key: found[key] for key in METADATA_KEYS if key in found}


def display_metadata(display: str, encoding: str, exposure: float) -> dict[str, str]:
    """The metadata a display-encoded file adds: display transform, encoding and exposure (stops)."""
    return metadata(display=display, encoding=encoding, exposure_ev=f"{exposure:g}")
