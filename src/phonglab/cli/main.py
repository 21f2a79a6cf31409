"""The ``phonglab`` command: the parser, dispatch and error reporting. Orchestrates; computes nothing itself.

Every command returns an `ExitCode` (the one table, `phonglab.cli.exit_codes`); `main` maps what a command
raises to one line on stderr and its exit code: bad input (an `InputError`, or any ValueError/TypeError) 2,
an OS error (about the file: a full disk names the file that did not fit) 1, a limit reached that no check
foresaw (MemoryError, RecursionError, OverflowError: named with the command's input) 1, Ctrl-C 130.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TypeVar

from .. import __version__
from .._lookup import choose
from ..batch.executors import one_line
from ..errors import InputError
from ..metadata import metadata
from . import batch
from .exit_codes import ExitCode
from .progress import Progress

__all__ = ["ExitCode", "main"]

_T = TypeVar("_T")

_BAR_DELAY = 0.5
"""Seconds of rendering before the progress bar shows (quick renders show none)."""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="phonglab",
        description="Render the Phong illumination model (the course slides' or OpenGL's fixed-function) "
        "to HDR OpenEXR and sRGB PNG.",
    )
    parser.add_argument("--version", action="version", version=f"phonglab {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    render = commands.add_parser(
        "render",
        help="render a scene file to OUTDIR/<name>.exr and OUTDIR/<name>.png",
        description="Render a TOML scene file (default: the built-in desk-lamp scene) to OUTDIR/<name>.exr "
        "(scene-linear, unclamped float32) and OUTDIR/<name>.png (exposure, clamp to [0, 1], sRGB encode). "
        "Existing files are replaced only once the new ones are complete.",
    )
    render.add_argument("scene", nargs="?", type=Path, help="scene file (default: the built-in default scene)")
    render.add_argument("-o", "--output", type=Path, default=Path("out"), metavar="OUTDIR",
                        help="output folder, created if needed (default: ./out)")
    render.add_argument("--aovs", action="store_true",
                        help="add EXR layers ambient/diffuse/specular/emission.RGB, N.XYZ, P.XYZ, Z and clipped.Y "
                        "(as layers, or with output.aovs = \"parts\" in a second part)")
    render.add_argument("--width", type=int, help="override render.width (pixels)")
    render.add_argument("--height", type=int, help="override render.height (pixels)")
    render.add_argument("--samples", type=int, help="override render.samples (n for n×n per pixel)")
    render.add_argument("--model", choices=("slides", "opengl"), help="override render.model")
    render.add_argument("--clamp", choices=("none", "final"), help="override render.clamp")
    render.add_argument("--exposure", type=float, metavar="EV", help="override output.exposure (stops)")
    render.add_argument("--bits", type=int, choices=(8, 16), help="override output.png.bits")
    render.add_argument("--half", action="store_true", help="write a half-float EXR (output.exr.half)")
    render.add_argument("--name", help="override output.name (base name of the files)")
    _display_options(render, default=None)
    render.add_argument("-q", "--quiet", action="store_true", help="no progress and no summary line")

    commands.add_parser("schema", help="print the scene file format as a JSON Schema",
                        description="Print the scene file format as a JSON Schema (draft 2020-12) for editors.")
    commands.add_parser("displays", help="list the display transforms (--display NAME)",
                        description="List the display transforms, one line each.")

    compare = commands.add_parser(
        "compare",
        help="what clamping to [0, 1] does to a render, or how wrong RGB multiplication is (--rgb-vs-spectral)",
        description="For an EXR or a scene (rendered first): write OUTDIR/report.json, report.md, contact.png "
        "(clip | display | overshoot heatmap | clip mask) and clipped.exr; for a scene also the clamped-vs-"
        "unclamped supersampling difference. With --rgb-vs-spectral (a spectral scene): rgb.exr, spectral.exr, "
        "delta_e.png (with a colour bar) and delta_e.json.",
    )
    compare.add_argument("input", type=Path, help="a render (.exr) or a scene file (.toml)")
    compare.add_argument("-o", "--output", type=Path, default=Path("compare"), metavar="OUTDIR",
                         help="output folder, created if needed (default: ./compare)")
    compare.add_argument("--rgb-vs-spectral", action="store_true",
                         help="render a spectral scene in RGB and in spectral mode and map their ΔE2000")
    compare.add_argument("--exposure", type=float, default=0.0, metavar="EV", help="exposure in stops (default 0)")
    _display_options(compare, default="reinhard")

    display = commands.add_parser(
        "display",
        help="make the PNG of an existing EXR again (other exposure, display, encoding or bits)",
        description="Write OUTDIR/NAME.png from an EXR (a render, or another tool's) through the render's PNG "
        "path: its working space from its tags (colorInteropID, else chromaticities, else phonglab's key), "
        "its phonglab:* provenance kept. With a render's output settings, a float32 EXR gives the render's "
        "PNG byte for byte.",
    )
    display.add_argument("input", type=Path, help="the EXR")
    display.add_argument("-o", "--output", type=Path, metavar="OUTDIR",
                         help="output folder, created if needed (default: the EXR's folder)")
    display.add_argument("--name", help="base name of the PNG (default: the EXR's)")
    display.add_argument("--exposure", type=float, default=0.0, metavar="EV", help="exposure in stops (default 0)")
    display.add_argument("--bits", type=int, choices=(8, 16), default=8, help="bits per channel (default 8)")
    _display_options(display, default="clip")
    display.add_argument("-q", "--quiet", action="store_true", help="no lines on stderr but errors and warnings")

    batch.add_command(commands)
    return parser


def _display_options(parser: argparse.ArgumentParser, default: str | None) -> None:
    shown = f" (default: {default})" if default else " (overrides output.display; default clip)"
    parser.add_argument("--display", metavar="NAME", default=default,
                        help=f"display transform, see 'phonglab displays'{shown}")
    parser.add_argument("--encoding", choices=("srgb", "gamma2.2", "display-p3"),
                        help="output encoding (default srgb: the piecewise sRGB curve)")
    parser.add_argument("--dither-seed", type=int, metavar="N", help="seeded dither before quantisation")
    parser.add_argument("--ocio-config", metavar="PATH", help="OpenColorIO config for --display aces/ocio")
    parser.add_argument("--ocio-display", metavar="NAME", help="OpenColorIO display")
    parser.add_argument("--ocio-view", metavar="NAME", help="OpenColorIO view")


def _overrides(args: argparse.Namespace) -> dict[tuple[str, ...], object]:
    """The scene keys the render options set: {(section, …, key): value} for the options given.

    (--exposure sets output.png.exposure too, which would otherwise win.)
    """
    given = {
        ("render", "width"): args.width, ("render", "height"): args.height, ("render", "samples"): args.samples,
        ("render", "model"): args.model, ("render", "clamp"): args.clamp,
        ("output", "exposure"): args.exposure, ("output", "png", "exposure"): args.exposure,
        ("output", "name"): args.name,
        ("output", "display"): args.display, ("output", "encoding"): args.encoding,
        ("output", "dither_seed"): args.dither_seed, ("output", "ocio_config"): args.ocio_config,
        ("output", "ocio_display"): args.ocio_display, ("output", "ocio_view"): args.ocio_view,
        ("output", "png", "bits"): args.bits, ("output", "exr", "half"): True if args.half else None,
    }
    return {keys: value for keys, value in given.items() if value is not None}


def _load_scene(path: Path | None, overrides: dict[tuple[str, ...], object]):
    """The scene file (default: the built-in one) with ``overrides`` applied."""
    from ..scene.load import DEFAULT_SCENE, load_scene

    return load_scene(DEFAULT_SCENE if path is None else path, overrides)


def _render(args: argparse.Namespace) -> int:
    from ..output import write_outputs
    from ..render import render

    scene = _load_scene(args.scene, _overrides(args))
    settings = scene.render
    progress = Progress(sys.stderr, label=f"rendering {settings.width}×{settings.height}", quiet=args.quiet,
                        delay=_BAR_DELAY)
    start = time.perf_counter()
    result = render(scene, aovs=args.aovs, progress=progress)
    paths = _reporting_warnings(write_outputs, scene, result, args.output)
    if not args.quiet:
        elapsed = time.perf_counter() - start
        print(f"phonglab: wrote {paths[0]} and {paths[1]} ({settings.width}×{settings.height}, "
              f"{settings.samples ** 2} samples/pixel, {elapsed:.2f} s)", file=sys.stderr)
    return ExitCode.OK


def _reporting_warnings(call: Callable[..., _T], *args: object) -> _T:
    """``call(*args)``, each warning it gives printed as one ``phonglab: warning:`` line on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = call(*args)
    for warning in caught:
        print(f"phonglab: warning: {warning.message}", file=sys.stderr)
    return value


_PLAIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
"""A file base name the output may have (as ``output.name`` in a scene file)."""


def _display(args: argparse.Namespace) -> int:
    from ..display.transforms import DISPLAYS
    from ..output import read_radiance, write_display
    from ..scene.types import OutputSettings

    choose(args.display, DISPLAYS, "display", key="--display")
    name = args.input.stem if args.name is None else args.name
    if not _PLAIN_NAME.fullmatch(name):
        raise InputError("must be a plain file name (letters, digits, . _ -)", key="--name", value=name)
    settings = OutputSettings(name=name, png_bits=args.bits, exposure=_exposure(args), display=args.display,
                              encoding=args.encoding or "srgb", dither_seed=args.dither_seed,
                              display_options=tuple(_display_params(args).items()))
    radiance = read_radiance(args.input)
    outdir = args.input.parent if args.output is None else args.output
    path = _reporting_warnings(write_display, radiance, outdir, settings)
    if not args.quiet:  # said once the PNG is written: a failing command prints its error line alone
        origin = f"from {radiance.attribute}" if radiance.attribute else "assumed: no colour-space attribute"
        print(f"phonglab: {args.input.name}: working space {radiance.space.name} ({origin})", file=sys.stderr)
        print(f"phonglab: wrote {path}", file=sys.stderr)
    return ExitCode.OK


def _schema(args: argparse.Namespace) -> int:
    from ..scene.load import json_schema

    print(json.dumps(json_schema(), indent=2, ensure_ascii=False))
    return ExitCode.OK


def _displays(args: argparse.Namespace) -> int:
    from ..display.transforms import list_displays

    names = list_displays()
    width = max(map(len, names))
    for name, description in names.items():
        print(f"{name:<{width}}  {description}")
    return ExitCode.OK


def _display_params(args: argparse.Namespace) -> dict[str, object]:
    params = {"ocio_config": args.ocio_config, "ocio_display": args.ocio_display, "ocio_view": args.ocio_view}
    return {key: value for key, value in params.items() if value is not None}


def _compare(args: argparse.Namespace) -> int:
    from ..display.transforms import DISPLAYS
    from ..reports.clamp import read_render, write_compare

    display = choose(args.display, DISPLAYS, "display", key="--display")
    exposure = _exposure(args)
    encoding = args.encoding or "srgb"
    read_from = ""  # said once the files are written: a failing command prints its error line alone
    if args.input.suffix.lower() == ".exr":
        if args.rgb_vs_spectral:
            raise InputError("needs a scene file, not a render", key="--rgb-vs-spectral", source=args.input.name)
        rgb, space, attribute = read_render(args.input)
        read_from = (f"phonglab: {args.input.name}: working space {space} "
                     f"({f'from {attribute}' if attribute else 'assumed: no colour-space attribute'})\n")
        samples = None
        provenance = metadata(source=args.input.name, working_space=space,
                              working_space_from=attribute or "assumed")
    else:
        scene = _load_scene(args.input, {})
        if args.rgb_vs_spectral:
            from ..reports.spectral import write_rgb_vs_spectral

            paths = write_rgb_vs_spectral(scene, args.output)
            print(f"phonglab: wrote {', '.join(str(p) for p in paths.values())}", file=sys.stderr)
            return ExitCode.OK
        from ..output import provenance as scene_provenance
        from ..render import render

        progress = Progress(sys.stderr, label="rendering", delay=_BAR_DELAY)
        result = render(scene, keep_samples=True, progress=progress)
        rgb, space, samples = result.over_background(), scene.render.colour_space, result.samples
        provenance = scene_provenance(scene)
    paths = write_compare(args.output, rgb, display, ev=exposure, working_space=space,
                          encoding=encoding, samples=samples, provenance=provenance, **_display_params(args))
    print(f"{read_from}phonglab: wrote {', '.join(str(p) for p in paths.values())}", file=sys.stderr)
    return ExitCode.OK


def _exposure(args: argparse.Namespace) -> float:
    """The ``--exposure`` of ``compare`` or ``display``, checked as a scene's ``output.exposure`` is."""
    from ..scene.schema import MAX_EXPOSURE

    if not abs(args.exposure) <= MAX_EXPOSURE:  # NaN too
        raise InputError(f"must be in [-{MAX_EXPOSURE:g}, {MAX_EXPOSURE:g}] EV", key="--exposure",
                         value=args.exposure)
    return float(args.exposure)


@dataclasses.dataclass(frozen=True)
class _Command:
    """How a command runs and how its end is reported.

    Attributes
    ----------
    run
        Does the command's work; returns its exit code.
    interrupted
        What Ctrl-C makes it say (after ``phonglab: ``).
    contained
        Report any other exception on one line with exit code 1 (the batch: a cluster or worker failure is
        not a bug in phonglab), instead of letting the traceback through.
    """

    run: Callable[[argparse.Namespace], int]
    interrupted: str = "interrupted"
    contained: bool = False


_COMMANDS = {"render": _Command(_render), "schema": _Command(_schema), "displays": _Command(_displays),
             "compare": _Command(_compare), "display": _Command(_display),
             "batch": _Command(batch.run_command, interrupted=batch.INTERRUPTED, contained=True)}


_EXHAUSTED = {MemoryError: "ran out of memory", RecursionError: "nested too deeply to process",
              OverflowError: "holds a number too large to compute with"}
"""Errors that say a limit was reached, not where: reported about the command's input, with what it was."""


def _exhausted(error: Exception) -> str | None:
    return next((text for kind, text in _EXHAUSTED.items() if isinstance(error, kind)), None)


def _exit_code(error: Exception, command: _Command) -> ExitCode | None:
    """The exit code for ``error``, or None to let it through (a bug: its traceback is wanted)."""
    if isinstance(error, (ValueError, TypeError)):  # InputError, and bad values found deeper down
        return ExitCode.BAD_INPUT
    if isinstance(error, OSError) or _exhausted(error) or command.contained:
        return ExitCode.FAILURE
    return None


def _subject(args: argparse.Namespace) -> str:
    """The input the command was given (its file), for an error that names none."""
    given = next((value for value in (getattr(args, name, None) for name in ("jobs", "input", "scene")) if value),
                 None)
    return str(given) if given is not None else f"phonglab {args.command}"


def _describe(error: Exception, args: argparse.Namespace) -> str:
    """The one line that reports ``error`` (an `InputError` is ``FILE: KEY: reason, got VALUE``)."""
    if isinstance(error, (ValueError, TypeError)):
        return str(error)
    if isinstance(error, OSError):
        reason = error.strerror or " ".join(str(error).split()) or type(error).__name__
        return f"{error.filename}: {reason}" if error.filename else reason
    exhausted = _exhausted(error)
    if exhausted:
        detail = " ".join(str(error).split())
        return f"{_subject(args)}: {exhausted} ({type(error).__name__}{f': {detail}' if detail else ''})"
    return one_line(error)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (also the console script's).

    Parameters
    ----------
    argv
        The arguments after ``phonglab`` (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        An `ExitCode`.
    """
    args = _parser().parse_args(argv)
    command = _COMMANDS[args.command]
    try:
        return command.run(args)
    except KeyboardInterrupt:
        print(f"phonglab: {command.interrupted}", file=sys.stderr)
        return ExitCode.INTERRUPTED
    except Exception as error:
        code = _exit_code(error, command)
        if code is None:
            raise
        print(f"phonglab: error: {_describe(error, args)}", file=sys.stderr)
        return code
