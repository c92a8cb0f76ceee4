"""The ``shaderbench`` command line: a thin front end over :class:`Workbench`.

Exit codes: 0 ok, 1 shader or project errors found, 2 usage errors. Diagnostics go to stderr
in GCC style; colour only on a TTY, and never when ``NO_COLOR`` is set.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shaderbench.errors import ShaderbenchError, ShaderCompileError

if TYPE_CHECKING:
    from shaderbench.glsl.diagnostics import Diagnostic
    from shaderbench.workbench import Workbench

__all__ = ["main"]

DEFAULT_PROJECT = "projects/phong_sphere"


# -- argument validators (raise ArgumentTypeError, as argparse wants) ---------------------
def _size(text: str) -> tuple[int, int]:
    parts = text.lower().replace("×", "x").split("x")
    try:
        if len(parts) == 1:
            w = h = int(parts[0])
        elif len(parts) == 2:
            w, h = int(parts[0]), int(parts[1])
        else:
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT like 512x512, got {text!r}"
        ) from None
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"size must be 1..8192 on each side, got {w}x{h}")
    return w, h


def _assignment(text: str) -> tuple[str, Any]:
    from shaderbench.workbench import parse_value

    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE like u_kd=0.5, got {text!r}")
    try:
        return name.strip(), parse_value(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _project(text: str) -> Path:
    return Path(text)


# -- output ---------------------------------------------------------------------------------
def _use_color(stream: Any) -> bool:
    if os.environ.get("NO_COLOR"):
        return False
    return bool(getattr(stream, "isatty", lambda: False)())


def _print_diagnostics(diagnostics: Sequence[Diagnostic], root: Path | None) -> None:
    color = _use_color(sys.stderr)
    for d in diagnostics:
        print(d.format(root, color=color), file=sys.stderr)


def _error(message: str) -> None:
    prefix = "\x1b[1;31merror:\x1b[0m" if _use_color(sys.stderr) else "error:"
    print(f"shaderbench: {prefix} {message}", file=sys.stderr)


def _open(args: argparse.Namespace) -> Workbench:
    from shaderbench.workbench import Workbench

    overrides = dict(getattr(args, "set", None) or [])
    return Workbench(
        args.project,
        mesh=getattr(args, "mesh", None),
        size=getattr(args, "size", None),
        uniforms=overrides,
    )


def _write_png(path: Path, rgba8: Any) -> None:
    from shaderbench.imaging import write_png

    write_png(path, rgba8)


# -- commands -------------------------------------------------------------------------------
def cmd_check(args: argparse.Namespace) -> int:
    wb = _open(args)
    diagnostics = wb.check()
    errors = [d for d in diagnostics if d.is_error]
    if args.json:
        from shaderbench.glsl.diagnostics import diagnostics_to_json

        print(diagnostics_to_json(diagnostics, Path.cwd()))
    else:
        _print_diagnostics(diagnostics, Path.cwd())
        if not errors:
            n = len(diagnostics)
            tail = f" ({n} warning{'s' if n != 1 else ''})" if n else ""
            print(f"{wb.manifest.name}: ok{tail}", file=sys.stderr)
    return 1 if errors else 0


def cmd_render(args: argparse.Namespace) -> int:
    wb = _open(args)
    ok = wb.compile()
    if not ok:
        _print_diagnostics(wb.diagnostics, Path.cwd())
        return 1
    frame = wb.render()
    _print_diagnostics(wb.all_diagnostics(), Path.cwd())
    _write_png(args.output, frame.rgba8)
    w, h = frame.size
    print(f"wrote {args.output} ({w}x{h}, {frame.render_s * 1000:.1f} ms)", file=sys.stderr)
    return 1 if any(d.is_error for d in wb.all_diagnostics()) else 0


# -- parser ---------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="shaderbench",
        description="A GLSL shader-prototyping workbench: live views of every shading term.",
    )
    from shaderbench import __version__

    parser.add_argument("--version", action="version", version=f"shaderbench {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    def project_arg(p: argparse.ArgumentParser, *, optional: bool = False) -> None:
        if optional:
            p.add_argument(
                "project",
                type=_project,
                nargs="?",
                default=Path(DEFAULT_PROJECT),
                help=f"project folder (default {DEFAULT_PROJECT})",
            )
        else:
            p.add_argument("project", type=_project, help="project folder (with shaderbench.toml)")

    def scene_args(p: argparse.ArgumentParser) -> None:
        p.add_argument("--size", type=_size, metavar="WxH", help="render size, e.g. 512x512")
        p.add_argument(
            "--set",
            type=_assignment,
            action="append",
            metavar="NAME=VALUE",
            help="override a uniform, e.g. --set u_shininess=64 --set u_light_color=1,0.9,0.8",
        )
        p.add_argument(
            "--mesh",
            metavar="PRIMITIVE|FILE",
            help="a built-in primitive (sphere, icosphere, cube, plane, torus, cylinder) "
            "or a mesh file (OBJ, glTF/GLB, PLY, STL, FBX)",
        )

    p = sub.add_parser(
        "check",
        help="compile the project's shaders and print diagnostics",
        description="Compile and link; print path:line:col: error: message. "
        "Exit 0 when clean, 1 when errors were found.",
    )
    project_arg(p)
    p.add_argument("--json", action="store_true", help="print diagnostics as JSON on stdout")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser(
        "render",
        help="render the project headless to a PNG",
        description="Render the final image (and views) headless.",
    )
    project_arg(p)
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        metavar="FILE.png",
        help="where to write the PNG",
    )
    scene_args(p)
    p.set_defaults(func=cmd_render)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or usage error (2)
        return int(exc.code or 0)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args))
    except ShaderCompileError as exc:
        _print_diagnostics(exc.diagnostics, Path.cwd())
        return 1
    except ShaderbenchError as exc:
        _error(str(exc))
        return 1
    except KeyboardInterrupt:
        print(file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1


if __name__ == "__main__":
    sys.exit(main())
