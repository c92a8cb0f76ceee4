"""``render`` and ``watch``: images of one project, headless (``inspect`` is in :mod:`.inspect`)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shaderbench.core.errors import ShaderbenchError, ShaderCompileError, UsageError
from shaderbench.core.paths import display_path
from shaderbench.frontends.cli.args import (
    add_png_level,
    add_project,
    add_scene,
    names_arg,
    open_workbench,
    pixel_arg,
    positive_int_arg,
)
from shaderbench.frontends.cli.console import error, print_diagnostics
from shaderbench.frontends.cli.outputs import (
    output_dir,
    output_file,
    write_png,
    write_view_pngs,
)

if TYPE_CHECKING:
    from shaderbench.workbench import Workbench

__all__ = ["add_render", "add_watch", "cmd_render", "cmd_watch"]


#: ``--views all`` renders at most this many views (one pass per max_draw_buffers - 1).
MAX_ALL_VIEWS = 64


def view_list(wb: Workbench, spec: str | None) -> list[str]:
    """The views ``--views`` names (deduplicated, in order); unknown names are usage errors."""
    from shaderbench.workbench import ViewError

    if spec is None:
        return []
    if spec.strip() == "all":
        names = wb.view_names()
        if len(names) > MAX_ALL_VIEWS:
            from shaderbench.glsl.diagnostics import Diagnostic

            print_diagnostics(
                [
                    Diagnostic(
                        "warning",
                        f"--views all: main() has {len(names):,} locals; rendering the first "
                        f"{MAX_ALL_VIEWS} (name others with --views N,L,...)",
                        wb.manifest.shaders.fragment,
                    )
                ],
                Path.cwd(),
            )
            names = names[:MAX_ALL_VIEWS]
        return names
    names = list(dict.fromkeys(n.strip() for n in spec.split(",") if n.strip()))
    if not names:
        raise UsageError(f"--views {spec!r} names no view (try --views all)")
    for n in names:
        try:
            wb.view(n)  # an unknown name is an error before anything renders
        except ViewError as exc:
            raise UsageError(f"--views: {exc}") from None
    return names


# --------------------------------------------------------------------------- render


def _arrows(wb: Workbench, args: argparse.Namespace) -> Any:
    """The arrows ``--arrows X,Y [--arrow-vars N,L]`` ask for (None without ``--arrows``);
    the legend is printed. A pixel outside the image or off the model, or a name that is
    no vec3 local there, is a usage error."""
    from shaderbench.workbench import ViewError

    if args.arrows is None:
        if args.arrow_vars is not None:
            raise UsageError("--arrow-vars needs --arrows X,Y (the pixel)")
        return None
    x, y = args.arrows
    w, h = wb.size
    if not (0 <= x < w and 0 <= y < h):
        raise UsageError(f"--arrows: pixel ({x}, {y}) is outside the {w}x{h} image")
    try:
        arrows = wb.arrows.at(x, y, args.arrow_vars)
    except ViewError as exc:
        flag = "--arrow-vars" if "is not a vec3 local" in str(exc) else "--arrows"
        raise UsageError(f"{flag}: {exc}") from None
    if not arrows.arrows.arrows:
        print(f"--arrows: no unit-length vec3 local at pixel ({x}, {y})", file=sys.stderr)
    for line in arrows.lines():
        print(line)
    return arrows


def cmd_render(args: argparse.Namespace) -> int:
    if args.output is None and args.out_dir is None and args.raw is None:
        raise UsageError("render needs -o FILE.png, --out-dir DIR or --raw FILE.npz")
    if args.arrows is not None and args.output is None:
        raise UsageError("--arrows draws into the -o FILE.png image")
    with open_workbench(args) as wb:
        if not wb.compile():
            print_diagnostics(wb.diagnostics, Path.cwd())
            return 1
        names = view_list(wb, args.views)
        if args.output is not None:
            output_file(args.output, wb)
        if args.raw is not None:
            output_file(args.raw, wb, suffix=".npz", magic=b"PK")
        if args.out_dir is not None:
            output_dir(args.out_dir)
        # mapped on the GPU (the views' display passes); raw values read when --raw asks,
        # and the final image's when its tile on the sheet counts its NaN and Inf
        raw_final = args.raw is not None or bool(names)
        frame = wb.render(views=names, display=True, raw_final=raw_final)
        arrows = _arrows(wb, args)
        print_diagnostics(wb.all_diagnostics(), Path.cwd())
        final = frame.rgba8 if arrows is None else wb.arrows.draw(frame.rgba8, arrows)
        wrote = _write_render(wb, frame, names, args, final)
        w, h = frame.size
        passes = (
            f", {len(names)} view{'s' if len(names) != 1 else ''} in {frame.passes} "
            f"pass{'es' if frame.passes > 1 else ''}"
        )
        print(
            f"wrote {', '.join(wrote)} ({w}x{h}{passes if names else ''}, "
            f"{frame.render_s * 1000:.1f} ms)",
            file=sys.stderr,
        )
        return 1 if any(d.is_error for d in wb.all_diagnostics()) else 0


def _write_render(
    wb: Workbench, frame: Any, names: Sequence[str], args: argparse.Namespace, final: Any
) -> list[str]:
    """Write what ``-o``, ``--out-dir`` and ``--raw`` ask for; the paths written. ``final``
    is the final image as ``-o`` shows it (with the arrows, when asked for)."""
    wrote = []
    if args.output is not None:
        if names:
            from shaderbench.imaging.sheet import contact_sheet

            tiles = []
            for name in dict.fromkeys(["final", *names]):
                mv = wb.display_view(name, frame)
                extra = [f"{k} {v}" for k, v in (("NaN", mv.nan), ("Inf", mv.inf)) if v]
                pixels = final if name == "final" else mv.pixels
                tiles.append((name, "  ".join([mv.label, *extra]), pixels))
            write_png(args.output, contact_sheet(tiles), args.png_level)
        else:
            write_png(args.output, final, args.png_level)
        wrote.append(str(args.output))
    if args.out_dir is not None:
        wrote.extend(write_view_pngs(wb, frame, names, args.out_dir, args.png_level))
    if args.raw is not None:
        _write_raw(args.raw, frame)
        wrote.append(str(args.raw))
    return wrote


def _write_raw(path: Path, frame: Any) -> None:
    """Each view's raw float32 (H, W, 4) array under its name (``#`` made ``_``), as .npz."""
    import io

    import numpy as np

    from shaderbench.core.fileio import write_atomic

    arrays = {"final": frame.final, **frame.views}
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez(buf, **{k.replace("#", "_"): v for k, v in arrays.items()})
    write_atomic(path, buf.getvalue())


def add_render(sub: Any) -> None:
    p = sub.add_parser(
        "render",
        help="render the project headless to a PNG",
        description="Render the final image (and views) headless.",
    )
    add_project(p)
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        metavar="FILE.png",
        help="where to write the PNG (a labelled contact sheet with --views)",
    )
    p.add_argument(
        "--views",
        metavar="N,L,...|all",
        help="views to render too: names of main()'s locals, or 'all'",
    )
    p.add_argument("--out-dir", type=Path, metavar="DIR", help="write one PNG per view into DIR")
    p.add_argument(
        "--raw",
        type=Path,
        metavar="FILE.npz",
        help="write each view's raw float32 (H, W, 4) array under its name",
    )
    p.add_argument(
        "--arrows",
        type=pixel_arg,
        metavar="X,Y",
        help="draw the vectors at pixel (X, Y) from the top-left as 3D arrows on the model, "
        "with a legend (name, value, dot and angle of each pair), into the -o image",
    )
    p.add_argument(
        "--arrow-vars",
        type=names_arg,
        metavar="N,L,R",
        help="the vec3 locals to draw (default: those of unit length at the pixel)",
    )
    add_png_level(p)
    add_scene(p)
    p.set_defaults(func=cmd_render, usage=p.format_usage)


# --------------------------------------------------------------------------- watch


class _Watch:
    """One ``watch`` run: renders and writes on every save, reports as it goes."""

    def __init__(self, wb: Workbench, args: argparse.Namespace):
        self.wb = wb
        self.args = args
        self.root = Path.cwd()
        self.names: list[str] = []

    def status(self, what: str) -> None:
        import time

        print(f"{time.strftime('%H:%M:%S')} {what}", file=sys.stderr, flush=True)

    def render_and_write(self) -> bool:
        """Render and write; a broken mesh, texture or output folder is reported and the
        loop goes on (the last good images stay)."""
        try:
            frame = self.wb.render(views=self.names, display=True, raw_final=False)
            out, level = self.args.output, self.args.png_level
            write_view_pngs(self.wb, frame, self.names, out, level, durable=False)
        except ShaderCompileError as exc:
            print_diagnostics(exc.diagnostics, self.root)
            return False
        except (ShaderbenchError, OSError) as exc:
            error(str(exc))
            self.status("the last good image stays")
            return False
        w, h = frame.size
        self.status(f"rendered {w}x{h} in {frame.render_s * 1000:.1f} ms -> {self.args.output}")
        return True

    def start(self) -> None:
        wb = self.wb
        wb.watch()  # before the first compile: a save made meanwhile is not missed
        if wb.compile():
            self.names = view_list(wb, self.args.views)
            self.render_and_write()
        else:
            print_diagnostics(wb.diagnostics, self.root)
            self.status("waiting for a good save")
        wb.watch()  # and now every include the compile found
        self.status(f"watching {len(wb.watched_files)} files (Ctrl-C to stop)")

    def loop(self) -> None:
        wb, args, root = self.wb, self.args, self.root
        renders = 0
        shown = wb.generation
        while args.count is None or renders < args.count:
            report = wb.poll(timeout=0.1)  # 0.1 s without a change: idle
            if report is None:
                self.idle()
                continue
            changed = ", ".join(sorted(display_path(p, root) for p in report.changed))
            if report.errors:
                print_diagnostics(report.errors, root)
                self.status(f"{changed}: errors; the last good image stays")
                continue
            print_diagnostics([d for d in wb.all_diagnostics() if not d.is_error], root)
            if wb.program is None or wb.generation == shown:
                self.status(f"{changed}: nothing to redo")
                continue
            if args.views and not self.names:
                self.names = view_list(wb, args.views)
            shown = wb.generation
            if wb.tweaking:
                self.status(f"{changed}: numbers only, shown without a compile")
            if self.render_and_write():
                renders += 1
            shown = wb.generation

    def idle(self) -> None:
        """The work left for idle time (tweak mode: the text drawn through uniforms is
        compiled, the next twin made); the image it gives is the one already written, within
        float rounding, so nothing is written again."""
        try:  # a step at a time, until there is none left or a change is waiting
            while self.wb.pending_change_delay() is None and self.wb.idle():
                pass
        except ShaderbenchError as exc:
            error(str(exc))


def cmd_watch(args: argparse.Namespace) -> int:
    with open_workbench(args) as wb:
        output_dir(args.output)
        run = _Watch(wb, args)
        run.start()
        try:
            run.loop()
        except KeyboardInterrupt:
            run.status("stopped")
    return 0


def add_watch(sub: Any) -> None:
    p = sub.add_parser(
        "watch",
        help="headless hot reload: re-render on every save",
        description="Watch the project's files (shaders, includes, manifest, "
        "mesh, textures) and re-render on every save; diagnostics "
        "are printed as they come, the last good image stays.",
    )
    add_project(p)
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        metavar="DIR",
        help="folder for final.png and one PNG per view",
    )
    p.add_argument("--views", metavar="N,L,...|all", help="views to write too")
    p.add_argument(
        "--count",
        type=positive_int_arg,
        metavar="N",
        help="stop after N re-renders (default: run until Ctrl-C)",
    )
    add_png_level(p)
    add_scene(p)
    p.set_defaults(func=cmd_watch, usage=p.format_usage)
