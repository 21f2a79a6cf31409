"""Lay the PNGs of a batch sweep out as a labelled grid (one row per value of the first swept key).

    python scripts/sweep_contact_sheet.py OUTDIR [--out sheet.png] [--scale 0.5]

Reads OUTDIR/manifest.jsonl, takes each successful job's PNG and its sweep values, and writes an 8-bit sRGB
contact sheet: rows are the first swept key's values, columns the second's.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from phonglab.io.png import read_png, write_png
from phonglab.reports.contact import PAD, Panel, contact_sheet


def latest_records(outdir: Path) -> list[dict]:
    """The last successful record of each job in the manifest, in job order."""
    records = {}
    for line in (outdir / "manifest.jsonl").read_text(encoding="utf-8").splitlines():
        record = json.loads(line)
        if record.get("status") == "ok" and "name" in record:
            records[record["name"]] = record
    return sorted(records.values(), key=lambda r: r["index"])


def downscale(image: np.ndarray, factor: int) -> np.ndarray:
    """Box-filter an (H, W, 3) uint8 image by an integer factor."""
    if factor == 1:
        return image
    h, w = image.shape[0] // factor * factor, image.shape[1] // factor * factor
    blocks = image[:h, :w].reshape(h // factor, factor, w // factor, factor, 3).astype(np.float64)
    return np.round(blocks.mean(axis=(1, 3))).astype(np.uint8)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdir", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="default: OUTDIR/contact.png")
    parser.add_argument("--downscale", type=int, default=2, help="integer shrink factor of each picture")
    args = parser.parse_args()
    records = latest_records(args.outdir)
    keys = list(records[0]["sweep"])
    rows: dict[str, list[Panel]] = {}
    for record in records:
        values = record["sweep"]
        image, _, _ = read_png(args.outdir / record["outputs"]["png"]["file"])
        label = ", ".join(f"{key.split('.')[-1]} {values[key]}" for key in keys)
        rows.setdefault(json.dumps(values[keys[0]]), []).append(Panel(label, downscale(image, args.downscale)))
    sheets = [contact_sheet(panels, min_size=1) for panels in rows.values()]
    width = max(sheet.shape[1] for sheet in sheets)
    padded = [np.pad(s, ((0, 0), (0, width - s.shape[1]), (0, 0)), mode="edge") for s in sheets]
    grid = np.concatenate([padded[0]] + [sheet[PAD:] for sheet in padded[1:]], axis=0)
    out = args.out or args.outdir / "contact.png"
    write_png(out, grid)
    print(f"wrote {out} ({grid.shape[1]}×{grid.shape[0]})")


if __name__ == "__main__":
    main()
