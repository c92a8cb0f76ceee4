"""Cost of views: final + 6 views in one MRT pass, against final alone and 6 separate passes.

For phong_sphere at 512x512 (issue: views). Median of at least 30 frames after warm-up,
timed with ``ctx.finish()`` and a wall clock (llvmpipe's timer queries do not measure
real time). The pass alone is timed (draw + finish); read-back is reported apart.

Goals: one-pass ratio (final + 6 views) / (final alone) <= 2.0; six separate passes at
least 1.8 times slower than the one pass.

    python benchmarks/bench_views.py [--frames 40] [--size 512]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TERMS = ["N", "L", "V", "R", "diffuse", "specular"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("project", nargs="?", default=str(ROOT / "projects" / "phong_sphere"))
    args = ap.parse_args()

    from shaderbench.workbench import Workbench

    wb = Workbench(args.project, size=(args.size, args.size))
    wb.compile()
    wb.render(views=TERMS)  # compile everything once

    def timed_pass(probes) -> float:
        program, outputs = wb.program_for(probes)
        wb.draw_pass(program, outputs)  # warm: uniforms, VAO, target, machine code
        times = []
        for _ in range(args.frames):
            t0 = time.perf_counter()
            wb.draw_pass(program, outputs, read=False)
            times.append(time.perf_counter() - t0)
        return statistics.median(times)

    probes = [wb.view(n).probe for n in TERMS]
    # interleave the variants over a few rounds so machine noise hits each alike
    results: dict[str, list[float]] = {"final": [], "one": [], "separate": []}
    for _ in range(3):
        results["final"].append(timed_pass([]))
        results["one"].append(timed_pass(probes))
        results["separate"].append(sum(timed_pass([p]) for p in probes))
    final, one, separate = (statistics.median(results[k]) for k in ("final", "one", "separate"))

    t0 = time.perf_counter()
    for _ in range(5):
        wb.render(views=TERMS)
    full = (time.perf_counter() - t0) / 5

    print(
        f"views benchmark: {Path(args.project).name} at {args.size}x{args.size}, "
        f"median of {args.frames} frames x 3 rounds, wall clock + ctx.finish()"
    )
    print(f"  final alone                 {final * 1000:8.2f} ms")
    print(
        f"  final + 6 views, one pass   {one * 1000:8.2f} ms   ratio {one / final:5.2f}  "
        f"(goal <= 2.0: {'ok' if one / final <= 2.0 else 'MISSED'})"
    )
    print(
        f"  6 views, 6 separate passes  {separate * 1000:8.2f} ms   ratio {separate / one:5.2f}"
        f" x the one pass (goal >= 1.8: {'ok' if separate / one >= 1.8 else 'MISSED'})"
    )
    print(f"  render(views=6) incl. read-back of every view: {full * 1000:.2f} ms")
    wb.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
