"""The ``phonglab`` command: the parser, dispatch and error reporting. Orchestrates; computes nothing itself.

Every command returns an `ExitCode` (the one table, `phonglab.cli.exit_codes`); `main` maps what a command
raises to one line on stderr and its exit code: bad input (an `InputError`, or any ValueError/TypeError) 2,
an OS error (about the file: a full disk names the file that did not fit) 1, a limit reached that no check
foresaw (MemoryError, RecursionError, OverflowError: named with the command's input) 1, Ctrl-C 130.

Each command imports what it needs when it runs: building the parser (and ``phonglab --version``) imports
nothing but the standard library and phonglab's light modules (no numpy, numba or colour-science).
"""

from __future__ import annotations

import argparse
import re
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple, TypeVar

from .. import __version__
from .._keys import format_key, parse_key, set_key
from ..errors import InputError, SceneError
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
    render.add_argument("scene", nargs="?", type=Path,
                        help="scene file, or - to read it from standard input (relative paths in it then resolve "
                        "against the working folder; default: the built-in default scene)")
    render.add_argument("-o", "--output", type=Path, default=Path("out"), metavar="OUTDIR",
                        help="output folder, created if needed (default: ./out)")
    render.add_argument("--aovs", action="store_true",
                        help="add EXR layers ambient/diffuse/specular/emission.RGB, N.XYZ, P.XYZ, Z and clipped.Y "
                        "(as output.aovs = true; output.aovs = \"parts\" puts them in a second part)")
    render.add_argument("--width", type=int, help="override render.width (pixels)")
    render.add_argument("--height", type=int, help="override render.height (pixels)")
    render.add_argument("--samples", type=int, help="override render.samples (n for n×n per pixel)")
    render.add_argument("--model", choices=("slides", "opengl"), help="override render.model")
    render.add_argument("--clamp", choices=("none", "final"), help="override render.clamp")
    render.add_argument("--exposure", type=float, metavar="EV", help="override output.exposure (stops)")
    render.add_argument("--bits", type=int, choices=(8, 16), help="override output.png.bits")
    half = render.add_mutually_exclusive_group()
    half.add_argument("--half", action="store_true", help="write a half-float EXR (output.exr.half = true)")
    half.add_argument("--no-half", action="store_true", help="write a 32-bit float EXR (output.exr.half = false)")
    _colour_space_option(render)
    render.add_argument("--name", help="override output.name (base name of the files)")
    _display_options(render, default=None)
    _set_option(render, "any scene key")
    _quiet_option(render, "no progress and no summary line")

    schema = commands.add_parser("schema", help="print the scene file format as a JSON Schema",
                                 description="Print the scene file format as a JSON Schema (draft 2020-12) for "
                                 "editors.")
    _quiet_option(schema, "accepted for scripts (the command writes nothing on stderr)")
    displays = commands.add_parser("displays", help="list the display transforms (--display NAME)",
                                   description="List the display transforms, one line each.")
    _quiet_option(displays, "accepted for scripts (the command writes nothing on stderr)")

    compare = commands.add_parser(
        "compare",
        help="what clamping to [0, 1] does to a render, or how wrong RGB multiplication is (--rgb-vs-spectral)",
        description="For an EXR or a scene (rendered first): write OUTDIR/report.json, report.md, contact.png "
        "(clip | display | overshoot heatmap | clip mask), clipped.exr and report.html; for a scene also the "
        "clamped-vs-unclamped supersampling difference. With --rgb-vs-spectral (a spectral scene): rgb.exr, "
        "spectral.exr, delta_e.png (with a colour bar) and delta_e.json.",
    )
    compare.add_argument("input", type=Path, help="a render (.exr), a scene file (.toml), or - for a scene on "
                         "standard input")
    compare.add_argument("-o", "--output", type=Path, default=Path("compare"), metavar="OUTDIR",
                         help="output folder, created if needed (default: ./compare)")
    compare.add_argument("--rgb-vs-spectral", action="store_true",
                         help="render a spectral scene in RGB and in spectral mode and map their ΔE2000")
    compare.add_argument("--exposure", type=float, default=0.0, metavar="EV", help="exposure in stops (default 0)")
    _display_options(compare, default="reinhard")
    _colour_space_option(compare)
    _set_option(compare, "any scene key, for a scene")
    _quiet_option(compare, "no progress and no summary line")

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
    _set_option(display, "output keys: output.exposure, output.png.bits, output.display …")
    _quiet_option(display, "no lines on stderr but errors and warnings")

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


def _colour_space_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--colour-space", metavar="NAME", help="override render.colour_space: the working space, "
                        "by name or OCIO interop ID (sRGB, ACEScg, Rec.2020, Display P3, lin_ap1_scene …)")


def _set_option(parser: argparse.ArgumentParser, keys: str) -> None:
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="settings",
                        help=f"set a key ({keys}) to a TOML value, e.g. lights[0].diffuse=[1, 0.9, 0.8]; a bare "
                        "word is a string (render.model=opengl); repeatable; applied after the other options")


def _quiet_option(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument("-q", "--quiet", action="store_true", help=what)


_BARE_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_.+-]*")
"""A ``--set`` value taken as a string when it is not TOML (``render.model=opengl``)."""


def _settings(args: argparse.Namespace, section: str | None = None) -> dict[tuple[str | int, ...], object]:
    """The ``--set KEY=VALUE`` options: {key path: value}, later ones winning; ``section``: the keys allowed."""
    settings: dict[tuple[str | int, ...], object] = {}
    for text in args.settings:
        key, equals, value = (part.strip() for part in text.partition("="))
        if not equals:
            raise InputError("expected KEY=VALUE", value=text, source="--set")
        try:
            path = parse_key(key)
        except InputError as error:
            raise error.within(source="--set") from None
        if section is not None and path[0] != section:
            raise InputError(f"phonglab {args.command} takes {section} keys only", key=key, source="--set")
        settings[path] = _toml_value(value, key)
    return settings


def _toml_value(text: str, key: str) -> object:
    """The TOML value ``text`` (a bare word: the string), for ``--set`` ``key``."""
    import tomllib

    try:
        document = tomllib.loads(f"value = {text}")
    except tomllib.TOMLDecodeError:
        document = {"value": text} if _BARE_WORD.fullmatch(text) else {}
    if list(document) != ["value"]:
        raise InputError("not a TOML value (quote a string: output.name='\"a b\"')", key=key, value=text,
                         source="--set")
    return document["value"]


def _from_settings(error: InputError, settings: dict[tuple[str | int, ...], object],
                   options: dict[tuple[str, ...], str] | None = None) -> InputError:
    """``error``, said to come from the option that set its key.

    That is ``--set`` where it is keyed on the way to, at or below one of ``settings``, else the named option of
    ``options`` (key path → option) at its key.
    """
    key = error.key or ""
    for path in settings:
        dotted = format_key(path)
        if key and any(a == b or a.startswith((f"{b}.", f"{b}[")) for a, b in ((key, dotted), (dotted, key))):
            return type(error)(error.reason, key=key, value=error.value, source="--set")
    option = next((option for path, option in (options or {}).items() if format_key(path) == key), None)
    return type(error)(error.reason, key=key, value=error.value, source=option) if option else error


_STDIN = "<stdin>"
"""What a scene read from standard input (``-``) is called in errors and in the files' provenance."""


_OPTION_KEYS = {("render", "width"): "--width", ("render", "height"): "--height",
                ("render", "samples"): "--samples", ("render", "colour_space"): "--colour-space",
                ("output", "name"): "--name", ("output", "dither_seed"): "--dither-seed"}
"""The scene keys of the named options whose values the loader checks (the others argparse does): an error
at the key names the option."""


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
        ("output", "png", "bits"): args.bits, ("render", "colour_space"): args.colour_space,
        ("output", "exr", "half"): True if args.half else False if args.no_half else None,
    }
    return {keys: value for keys, value in given.items() if value is not None}


def _load_scene(path: Path | None, args: argparse.Namespace, overrides: dict[tuple[str, ...], object]):
    """The scene file (default: the built-in one; ``-``: standard input) with ``overrides``, then ``--set``."""
    from ..io.files import read_stream
    from ..scene.load import DEFAULT_SCENE, load_scene, scene_from_toml

    settings = _settings(args)
    changes = {**overrides, **settings}
    try:
        if path is not None and str(path) == "-":
            if sys.stdin is None or sys.stdin.isatty():
                raise InputError("reads the scene from standard input, which is a terminal: pipe one in "
                                 "(cat scene.toml | phonglab render -)", source="-")
            content = read_stream(sys.stdin.buffer, _STDIN, "scene", SceneError)
            return scene_from_toml(content, label=_STDIN, folder=Path.cwd(), source=Path(_STDIN),
                                   overrides=changes)
        return load_scene(DEFAULT_SCENE if path is None else path, changes)
    except InputError as error:
        raise _from_settings(error, settings, {path: option for path, option in _OPTION_KEYS.items()
                                               if path in overrides}) from None


def _render(args: argparse.Namespace) -> int:
    from ..output import write_outputs
    from ..render import render

    scene = _load_scene(args.scene, args, _overrides(args))
    settings = scene.render
    progress = Progress(sys.stderr, label=f"rendering {settings.width}×{settings.height}", quiet=args.quiet,
                        delay=_BAR_DELAY)
    start = time.perf_counter()
    result = render(scene, aovs=args.aovs or scene.output.aovs, progress=progress)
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


def _display(args: argparse.Namespace) -> int:
    from .._lookup import choose
    from .._validate import PLAIN_NAME
    from ..display.transforms import DISPLAYS
    from ..output import read_radiance, write_display

    choose(args.display, DISPLAYS, "display", key="--display")
    name = args.input.stem if args.name is None else args.name
    if not PLAIN_NAME.fullmatch(name):
        raise InputError("must be a plain file name (letters, digits, . _ -)", key="--name", value=name)
    settings = _display_settings(args, name)
    radiance = read_radiance(args.input)
    outdir = args.input.parent if args.output is None else args.output
    path = _reporting_warnings(write_display, radiance, outdir, settings)
    if not args.quiet:  # said once the PNG is written: a failing command prints its error line alone
        origin = f"from {radiance.attribute}" if radiance.attribute else "assumed: no colour-space attribute"
        print(f"phonglab: {args.input.name}: working space {radiance.space.name} ({origin})", file=sys.stderr)
        print(f"phonglab: wrote {path}", file=sys.stderr)
    return ExitCode.OK


def _display_settings(args: argparse.Namespace, name: str):
    """``display``'s options, then its ``--set output.…`` keys, as the `OutputSettings` a scene's [output] makes."""
    from ..scene.load import output_settings

    given = {"encoding": args.encoding, "dither_seed": args.dither_seed, **_display_params(args)}
    table = {"name": name, "exposure": _exposure(args), "display": args.display, "png": {"bits": args.bits},
             **{key: value for key, value in given.items() if value is not None}}
    settings = _settings(args, section="output")
    document = {"output": table}
    try:
        for path, value in settings.items():
            set_key(document, path, value)
        return output_settings(document["output"], label=f"phonglab {args.command}")
    except InputError as error:
        raise _from_settings(error.within(source="--set") if error.source is None else error, settings) from None


def _schema(args: argparse.Namespace) -> int:
    import json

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
    from .._lookup import choose
    from ..display.transforms import DISPLAYS
    from ..metadata import metadata
    from ..reports.clamp import read_render, write_compare

    display = choose(args.display, DISPLAYS, "display", key="--display")
    exposure = _exposure(args)
    encoding = args.encoding or "srgb"
    read_from = ""  # said once the files are written: a failing command prints its error line alone
    if args.input.suffix.lower() == ".exr":
        scene_only = {"--rgb-vs-spectral": args.rgb_vs_spectral, "--colour-space": args.colour_space,
                      "--set": args.settings}
        for option in (option for option, given in scene_only.items() if given):
            raise InputError("needs a scene file, not a render", key=option, source=args.input.name)
        rgb, space, attribute = read_render(args.input)
        read_from = (f"phonglab: {args.input.name}: working space {space} "
                     f"({f'from {attribute}' if attribute else 'assumed: no colour-space attribute'})\n")
        samples = None
        provenance = metadata(source=args.input.name, working_space=space,
                              working_space_from=attribute or "assumed")
    else:
        given = {("render", "colour_space"): args.colour_space}
        scene = _load_scene(args.input, args, {keys: value for keys, value in given.items() if value is not None})
        if args.rgb_vs_spectral:
            from ..reports.spectral import write_rgb_vs_spectral

            paths = write_rgb_vs_spectral(scene, args.output)
            if not args.quiet:
                print(f"phonglab: wrote {', '.join(str(p) for p in paths.values())}", file=sys.stderr)
            return ExitCode.OK
        from ..output import provenance as scene_provenance
        from ..render import render

        progress = Progress(sys.stderr, label="rendering", quiet=args.quiet, delay=_BAR_DELAY)
        result = render(scene, keep_samples=True, progress=progress)
        rgb, space, samples = result.over_background(), scene.render.colour_space, result.samples
        provenance = scene_provenance(scene)
    paths = write_compare(args.output, rgb, display, ev=exposure, working_space=space,
                          encoding=encoding, samples=samples, provenance=provenance, **_display_params(args))
    if not args.quiet:
        print(f"{read_from}phonglab: wrote {', '.join(str(p) for p in paths.values())}", file=sys.stderr)
    return ExitCode.OK


def _exposure(args: argparse.Namespace) -> float:
    """The ``--exposure`` of ``compare`` or ``display``, checked as a scene's ``output.exposure`` is."""
    from ..scene.schema import MAX_EXPOSURE

    if not abs(args.exposure) <= MAX_EXPOSURE:  # NaN too
        raise InputError(f"must be in [-{MAX_EXPOSURE:g}, {MAX_EXPOSURE:g}] EV", key="--exposure",
                         value=args.exposure)
    return float(args.exposure)


class _Command(NamedTuple):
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
    from ..batch.executors import one_line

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
