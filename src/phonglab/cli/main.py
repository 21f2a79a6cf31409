"""The ``phonglab`` command: argument parsing, exit codes, progress. Orchestrates; computes nothing itself.

Exit codes: 0 success, 2 bad input (one line on stderr, no traceback, no output file), 1 anything else.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

from .. import __version__

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2


class _Progress:
    """A progress bar on stderr when it is a terminal; silent otherwise (a summary line is printed after)."""

    def __init__(self, label: str, enabled: bool) -> None:
        self.label = label
        self.enabled = enabled and sys.stderr.isatty()
        self.start = time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or time.perf_counter() - self.start < 0.5:
            return
        width = 30
        filled = width * done // max(total, 1)
        sys.stderr.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {100 * done // total:3d}%")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()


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
                        help="add EXR layers ambient/diffuse/specular/emission.RGB, N.XYZ, P.XYZ, Z and clipped")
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

    from ..batch.jobs import add_command

    add_command(commands)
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
    """The scene keys the render options set: {(section, …, key): value} for the options given (--exposure
    sets output.png.exposure too, which would otherwise win)."""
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
    progress = _Progress(f"rendering {settings.width}×{settings.height}", not args.quiet)
    start = time.perf_counter()
    result = render(scene, aovs=args.aovs, progress=progress)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        paths = write_outputs(scene, result, args.output)
    for warning in caught:
        print(f"phonglab: warning: {warning.message}", file=sys.stderr)
    if not args.quiet:
        elapsed = time.perf_counter() - start
        print(f"phonglab: wrote {paths[0]} and {paths[1]} ({settings.width}×{settings.height}, "
              f"{settings.samples ** 2} samples/pixel, {elapsed:.2f} s)", file=sys.stderr)
    return EXIT_OK


def _schema(args: argparse.Namespace) -> int:
    from ..scene.load import json_schema

    print(json.dumps(json_schema(), indent=2, ensure_ascii=False))
    return EXIT_OK


def _displays(args: argparse.Namespace) -> int:
    from ..display.transforms import list_displays

    names = list_displays()
    width = max(map(len, names))
    for name, description in names.items():
        print(f"{name:<{width}}  {description}")
    return EXIT_OK


def _display_params(args: argparse.Namespace) -> dict[str, object]:
    params = {"ocio_config": args.ocio_config, "ocio_display": args.ocio_display, "ocio_view": args.ocio_view}
    return {key: value for key, value in params.items() if value is not None}


def _compare(args: argparse.Namespace) -> int:
    from ..reports.clamp import read_render, write_compare
    from ..display.transforms import DISPLAYS

    if args.display not in DISPLAYS:
        raise ValueError(f"--display: unknown display {args.display!r}; choose one of: {', '.join(DISPLAYS)}")
    encoding = args.encoding or "srgb"
    if args.input.suffix.lower() == ".exr":
        if args.rgb_vs_spectral:
            raise ValueError(f"{args.input.name}: --rgb-vs-spectral needs a scene file, not a render")
        rgb, space = read_render(args.input)
        samples, provenance = None, {"source": args.input.name}
    else:
        scene = _load_scene(args.input, {})
        if args.rgb_vs_spectral:
            from ..reports.spectral import write_rgb_vs_spectral

            paths = write_rgb_vs_spectral(scene, args.output)
            print(f"phonglab: wrote {', '.join(str(p) for p in paths.values())}", file=sys.stderr)
            return EXIT_OK
        from ..output import provenance as scene_provenance
        from ..render import render

        result = render(scene, keep_samples=True, progress=_Progress("rendering", True))
        rgb, space, samples = result.rgb, scene.render.colour_space, result.samples
        provenance = scene_provenance(scene)
    paths = write_compare(args.output, rgb, args.display, ev=args.exposure, working_space=space,
                          encoding=encoding, samples=samples, provenance=provenance, **_display_params(args))
    print(f"phonglab: wrote {', '.join(str(p) for p in paths.values())}", file=sys.stderr)
    return EXIT_OK


_COMMANDS = {"render": _render, "schema": _schema, "displays": _displays, "compare": _compare,
             "batch": lambda args: args.func(args)}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (also used as the console script's)."""
    args = _parser().parse_args(argv)
    try:
        return _COMMANDS[args.command](args)
    except (ValueError, TypeError) as error:
        print(f"phonglab: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:
        where = f" {error.filename}" if error.filename else ""
        print(f"phonglab: error:{where}: {error.strerror or error}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print("phonglab: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
