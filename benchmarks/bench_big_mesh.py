"""A 1M-triangle mesh: file load time and first-frame time (issue: meshes and textures).

Writes a UV sphere of about one million triangles as binary PLY (positions, normals, UVs),
then times `load_mesh` (trimesh + checks + tangents) and the first render of baker_house's
textured Phong on it at 512x512 (vertex upload, program, llvmpipe's first-draw compile),
and a second frame.

    python benchmarks/bench_big_mesh.py [--triangles 1000000]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def write_ply(path: Path, mesh) -> None:
    n = mesh.n_vertices
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {n}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "property float s\nproperty float t\n"
        f"element face {mesh.n_triangles}\nproperty list uchar uint vertex_indices\nend_header\n"
    )
    verts = np.concatenate([mesh.positions, mesh.normals, mesh.uvs], axis=1).astype("<f4")
    faces = np.empty(mesh.n_triangles, dtype=[("n", "u1"), ("i", "<u4", (3,))])
    faces["n"] = 3
    faces["i"] = mesh.indices
    with path.open("wb") as f:
        f.write(header.encode("ascii"))
        f.write(verts.tobytes())
        f.write(faces.tobytes())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    args = ap.parse_args()

    from shaderbench.geometry import load_mesh, uv_sphere
    from shaderbench.workbench import Workbench

    rings = max(4, int(math.sqrt(args.triangles / 4)))
    segments = max(4, args.triangles // (2 * rings))
    sphere = uv_sphere(segments=segments, rings=rings)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.ply"
        write_ply(path, sphere)
        size_mb = path.stat().st_size / 2**20
        t0 = time.perf_counter()
        mesh = load_mesh(path)
        load_s = time.perf_counter() - t0

        wb = Workbench(ROOT / "projects" / "phong_sphere", mesh=path, size=(512, 512))
        wb.compile()
        t0 = time.perf_counter()
        frame = wb.render()  # loads again through the Workbench, uploads, first draw
        first_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        wb.render()
        second_s = time.perf_counter() - t0
        covered = float((np.abs(frame.final[..., :3] - 0.08).sum(axis=-1) > 0.05).mean())
        wb.close()
    print(
        f"1M-triangle mesh: {mesh.n_triangles:,} triangles, {mesh.n_vertices:,} vertices, "
        f"binary PLY {size_mb:.0f} MiB"
    )
    print(f"  load_mesh (trimesh, checks, tangents)   {load_s * 1000:8.0f} ms")
    print(f"  first frame at 512x512 (load + upload)  {first_s * 1000:8.0f} ms")
    print(f"  next frame                              {second_s * 1000:8.0f} ms")
    print(f"  image coverage {covered:.0%} (the sphere is on screen)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
