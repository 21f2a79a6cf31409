"""``phonglab compare`` (and ``phonglab display``) on EXR inputs a hostile user would give them.

Each example takes one of a few valid EXRs (phonglab's float32 and half with AOV layers, a two-part file,
an uncompressed one, a tiled one written by OpenImageIO) and mutates it at the byte level: header attributes
deleted, retyped or filled with random bytes, data windows huge, negative or inverted, channels missing,
retyped or subsampled, the version flags changed, the file truncated, chunk bytes or a part number
overwritten, random bytes, plus special paths (``/dev/zero``, a FIFO, a folder, a dangling link) and odd
options on valid files. The command runs in this process with a bounded time, and its outcome must be one of

- exit 0, the command's files in OUTDIR and nothing else, no warning lines;
- exit 2, exactly one stderr line ``phonglab: error: …`` naming the input file (or the option), OUTDIR not
  created.

Never a traceback, another exit code, a line printed by the OpenEXR library, a left-over temporary or a hang.
The seed is fixed (derandomized, no example database), so a failure reproduces with the same pytest command;
hypothesis prints the falsifying example (the mutation, as data).
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, seed, settings
from hypothesis import strategies as st

from helpers import exr_bytes
from helpers.limits import time_limit
from phonglab.cli.main import main
from phonglab.io.exr import write_exr

EXAMPLES = 240
"""Examples per command (the issue asks for at least 200)."""
CASE_SECONDS = 60
"""The most one example may take before it counts as a hang."""

_OUTPUTS = {"compare": {"report.json", "report.md", "contact.png", "clipped.exr", "report.html"}}
_ATTRIBUTES = ("channels", "compression", "dataWindow", "displayWindow", "lineOrder", "pixelAspectRatio",
               "screenWindowCenter", "screenWindowWidth", "chromaticities", "colorInteropID", "type", "name",
               "chunkCount", "tiles")
_TYPES = ("box2i", "chlist", "compression", "string", "int", "float", "v2f", "lineOrder", "chromaticities",
          "bogus")


def _bases() -> dict[str, bytes]:
    """The valid EXRs the mutations start from, name → bytes."""
    import tempfile

    rng = np.random.default_rng(13)
    rgb = rng.normal(0.6, 0.8, (6, 8, 3)).astype(np.float32)
    layers = {"N": (rng.normal(size=(6, 8, 3)), ("X", "Y", "Z")), "Z": (rng.random((6, 8)), None)}
    bases = {}
    with tempfile.TemporaryDirectory() as folder:
        for name, options in {
            "float": {"interop_id": "lin_rec709_scene"},
            "half_layers": {"half": True, "layers": layers, "float_layers": ("N", "Z")},
            "parts": {"layers": layers, "parts": True},
            "none": {"compression": "none"},
        }.items():
            bases[name] = write_exr(Path(folder) / f"{name}.exr", rgb, **options).read_bytes()
        bases["oiio_tiled"] = _oiio_tiled(Path(folder) / "tiled.exr", rgb)
    return bases


def _oiio_tiled(path: Path, rgb: np.ndarray) -> bytes:
    """A tiled EXR written by OpenImageIO (another tool's file)."""
    import OpenImageIO as oiio

    spec = oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, "half")
    spec.tile_width = spec.tile_height = 4
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec), oiio.geterror()
    assert out.write_image(rgb), out.geterror()
    out.close()
    return path.read_bytes()


BASES = _bases()

_ints = st.one_of(st.integers(-3, 12), st.integers(-2**31, 2**31 - 1),
                  st.sampled_from([2**31 - 1, -2**31, 65535, 100_000, 2**20]))
_base = st.sampled_from(sorted(BASES))
MUTATIONS = st.one_of(
    st.tuples(st.just("delete"), _base, st.sampled_from(_ATTRIBUTES)),
    st.tuples(st.just("data_window"), _base, _ints, _ints, _ints, _ints),
    st.tuples(st.just("channel"), _base, st.integers(0, 7),
              st.sampled_from(["drop", "type", "sampling", "rename"]), _ints, st.sampled_from(["", "R", "G", "Q.R"])),
    st.tuples(st.just("attr_bytes"), _base, st.sampled_from(_ATTRIBUTES), st.binary(max_size=40)),
    st.tuples(st.just("attr_type"), _base, st.sampled_from(_ATTRIBUTES), st.sampled_from(_TYPES)),
    st.tuples(st.just("version"), _base, st.integers(0, 0xFFFF)),
    st.tuples(st.just("truncate"), _base, st.floats(0.0, 0.999)),
    st.tuples(st.just("overwrite"), _base, st.floats(0.0, 0.999), st.binary(min_size=1, max_size=16)),
    st.tuples(st.just("part_number"), st.just("parts"), _ints),
    st.tuples(st.just("random"), st.booleans(), st.binary(max_size=3000)),
    st.tuples(st.just("special"), st.sampled_from(["dev_zero", "fifo", "folder", "link_dev_zero", "empty",
                                                   "missing", "dangling_link"])),
    st.tuples(st.just("options"), _base,
              st.sampled_from(["0", "-4", "3.5", "40", "-1e6", "1e308", "nan", "inf", "-inf"]),
              st.sampled_from(["reinhard", "clip", "filmic", "agx", "logarithmic", "no-such-display"]),
              st.sampled_from([None, "srgb", "gamma2.2", "display-p3"])),
)


def _mutated(case: tuple) -> bytes:
    """The bytes of the file a byte-level mutation gives."""
    kind, base = case[0], BASES[case[1]]
    parsed = exr_bytes.parse(base)
    part = parsed.parts[0]
    if kind == "delete":
        parsed.parts[0] = [a for a in part if a.name != case[2]]
    elif kind == "data_window":
        for attribute in part:
            if attribute.name == "dataWindow":
                attribute.value = exr_bytes.box2i(*case[2:])
    elif kind == "channel":
        _mutate_channel(parsed.attribute("channels"), *case[2:])
    elif kind in ("attr_bytes", "attr_type"):
        for attribute in part:
            if attribute.name == case[2]:
                if kind == "attr_bytes":
                    attribute.value = case[3]
                else:
                    attribute.type = case[3]
    elif kind == "version":
        parsed.version = case[2]
    elif kind == "truncate":
        return base[: int(len(base) * case[2])]
    elif kind == "overwrite":
        data = bytearray(base)
        at = int(len(data) * case[2])
        data[at: at + len(case[3])] = case[3]
        return bytes(data[: len(base)])
    elif kind == "part_number":
        data = bytearray(base)
        first = struct.unpack_from("<Q", base, len(base) - len(parsed.rest))[0]
        data[first: first + 4] = struct.pack("<i", case[2])
        return bytes(data)
    return parsed.to_bytes()


def _mutate_channel(attribute: exr_bytes.Attribute, index: int, how: str, number: int, name: str) -> None:
    channels = exr_bytes.channels_of(attribute.value)
    index %= len(channels)
    if how == "drop":
        del channels[index]
    elif how == "type":
        channels[index] = (channels[index][0], number, *channels[index][2:])
    elif how == "sampling":
        channels[index] = (channels[index][0], channels[index][1], number, number)
    else:
        channels[index] = (name, *channels[index][1:])
    attribute.value = exr_bytes.chlist(channels)


def _input(case: tuple, folder: Path) -> Path:
    """Create the case's input in ``folder``; returns its path."""
    path = folder / "input.exr"
    kind = case[0]
    if kind == "random":
        path.write_bytes((exr_bytes.MAGIC if case[1] else b"") + case[2])
    elif kind == "special":
        special = case[1]
        if special == "dev_zero":
            return Path("/dev/zero")
        if special == "fifo":
            os.mkfifo(path)
        elif special == "folder":
            path.mkdir()
        elif special == "link_dev_zero":
            path.symlink_to("/dev/zero")
        elif special == "empty":
            path.write_bytes(b"")
        elif special == "dangling_link":
            path.symlink_to(folder / "nowhere.exr")
    elif kind == "options":
        path.write_bytes(BASES[case[1]])
    else:
        path.write_bytes(_mutated(case))
    return path


def _arguments(command: str, case: tuple, path: Path, outdir: Path) -> list[str]:
    arguments = [command, str(path), "-o", str(outdir)]
    if case[0] == "options":
        _, _, exposure, display, encoding = case
        arguments += [f"--exposure={exposure}", "--display", display]
        if encoding:
            arguments += ["--encoding", encoding]
    return arguments




def _expected_outputs(command: str, path: Path) -> set[str]:
    return _OUTPUTS.get(command, {f"{path.stem}.png"})


def _check_case(command: str, case: tuple, folder: Path, capfd) -> None:
    """Run one case and assert the documented outcome."""
    path = _input(case, folder)
    before = sorted(p.name for p in folder.iterdir())
    outdir = folder / "out"
    capfd.readouterr()
    with time_limit(CASE_SECONDS):
        code = main(_arguments(command, case, path, outdir))
    captured = capfd.readouterr()
    lines = captured.err.splitlines()
    assert "Traceback" not in captured.err, captured.err
    assert not [line for line in lines if "warning" in line.lower()], captured.err
    assert all(line.startswith("phonglab: ") for line in lines), captured.err
    assert code in (0, 2), (code, captured.err)
    after = sorted(p.name for p in folder.iterdir() if p.name != "out")
    assert after == before, f"left in the input folder: {sorted(set(after) - set(before))}"
    if code == 2:
        event(f"{command}: rejected")
        assert len(lines) == 1 and lines[0].startswith("phonglab: error: "), captured.err
        named = [path.name, "--exposure", "--display", "--encoding"]
        assert any(word in lines[0] for word in named), lines[0]
        assert not outdir.exists(), sorted(p.name for p in outdir.iterdir())
    else:
        event(f"{command}: accepted")
        assert {p.name for p in outdir.iterdir()} == _expected_outputs(command, path), captured.err


def _commands() -> list[str]:
    """``compare``, and ``display`` where this phonglab has it."""
    try:
        main(["display", "--help"])
    except SystemExit as exit_:
        return ["compare", "display"] if exit_.code == 0 else ["compare"]
    return ["compare"]


@pytest.mark.parametrize("command", _commands())
@seed(20260613)
@settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True, print_blob=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(case=MUTATIONS)
def test_exr_input_is_read_or_rejected_on_one_line(command, case, tmp_path_factory, capfd):
    event(f"mutation: {case[0]}")
    _check_case(command, case, tmp_path_factory.mktemp("case"), capfd)
