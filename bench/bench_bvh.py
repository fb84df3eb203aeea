"""Ray queries per second: inei's numba BVH against Embree, side by side.

Scenes: the Cornell box (McGuire's OBJ, 36 triangles) and the Stanford bunny subdivided to
about 1M triangles. Rays: primary camera rays (in raster order) and random "bounce" rays
leaving points on the surfaces, as a path tracer sends them. Three ray casters get the
same rays:

* numba BVH: :class:`inei.geometry.bvh.BVH`, a parallel numba loop over the rays;
* Embree from numba: rtcIntersect1 / rtcOccluded1 called one ray at a time from the same
  parallel numba loop (:mod:`inei.geometry.embree`), as the path tracer's megakernel does;
* embreex: ``EmbreeScene.run(origins, directions, output=1)`` (its batch API, which the
  megakernel cannot use).

Rates are rays per wall second with every core, and per CPU second (fair to a single-
threaded caller).

    python bench/bench_bvh.py [--rays 1000000] [--repeats 3]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ASSETS = ROOT / "../shared/assets"
CORNELL = ASSETS / "cornellbox-mcguire/akuna/CornellBox-Original.obj"
BUNNY = ASSETS / "common-3d-test-models/data/stanford-bunny.obj"


def load_triangles(path: Path) -> tuple[np.ndarray, np.ndarray]:
    from inei.io.meshes import load_mesh

    mesh = load_mesh(path)
    return mesh.positions, mesh.faces.astype(np.int64)


def bunny_million() -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    positions, faces = load_triangles(BUNNY)
    while len(faces) < 900_000:
        positions, faces = trimesh.remesh.subdivide(positions, faces)
    return positions, faces


def camera_rays(positions, count):
    """Coherent primary rays in raster order from a camera in front of the bounding box."""
    lo, hi = positions.min(0), positions.max(0)
    centre, radius = (lo + hi) / 2, np.linalg.norm(hi - lo) / 2
    side = int(np.sqrt(count))
    eye = centre + np.array([0.0, 0.0, 2.5 * radius])
    gy, gx = np.meshgrid(np.linspace(hi[1], lo[1], side), np.linspace(lo[0], hi[0], side), indexing="ij")
    targets = np.stack([gx.ravel(), gy.ravel(), np.full(side * side, centre[2])], axis=1)
    directions = targets - eye
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return np.ascontiguousarray(np.broadcast_to(eye, directions.shape)), directions


def bounce_rays(positions, faces, count, rng):
    """Incoherent rays leaving random surface points in random directions of the front hemisphere."""
    lo, hi = positions.min(0), positions.max(0)
    radius = np.linalg.norm(hi - lo) / 2
    a, b, c = (positions[faces[:, k]] for k in range(3))
    keep = np.flatnonzero(np.linalg.norm(np.cross(b - a, c - a), axis=1) > 0)
    face = keep[rng.integers(0, len(keep), count)]
    a, b, c = (positions[faces[face, k]] for k in range(3))
    r1, r2 = rng.random((2, count, 1))
    s = np.sqrt(r1)
    points = (1 - s) * a + s * (1 - r2) * b + s * r2 * c
    normals = np.cross(b - a, c - a)
    directions = rng.normal(size=(count, 3))
    directions *= np.where(np.sum(directions * normals, axis=1, keepdims=True) < 0, -1.0, 1.0)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return points + 1e-4 * radius * directions, directions


def best_of(repeats, function):
    """(best wall seconds, best CPU seconds, result) of ``repeats`` calls."""
    walls, cpus = [], []
    for _ in range(repeats):
        start, cpu = time.perf_counter(), time.process_time()
        result = function()
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    return min(walls), min(cpus), result


def embree_from_numba(positions, faces):
    """Closest-hit and any-hit batch functions calling Embree's C API ray by ray from numba."""
    from numba import njit, prange

    from inei.geometry import embree
    from inei.integrators.kernels import EmbreeTracer, any_triangle, closest_triangle, new_scratch

    scene = embree.EmbreeScene.build(positions, faces)
    intersect, occlude = embree.query_functions()
    tracer = EmbreeTracer(scene.handle, intersect, occlude)

    @njit(parallel=True)
    def cast(tracer, origins, directions, closest):
        """Per ray: the nearest triangle's index (closest) or 1/0 for hit/miss (any hit)."""
        n = origins.shape[0]
        result = np.empty(n, np.int64)
        for chunk in prange((n + 1023) // 1024):
            stack, words, floats = new_scratch()
            for i in range(chunk * 1024, min(n, chunk * 1024 + 1024)):
                o = (origins[i, 0], origins[i, 1], origins[i, 2])
                d = (directions[i, 0], directions[i, 1], directions[i, 2])
                if closest:
                    result[i] = closest_triangle(tracer, o, d, np.inf, stack, words, floats)[1]
                else:
                    result[i] = any_triangle(tracer, o, d, np.inf, stack, words, floats)
        return result

    return (lambda o, d: cast(tracer, o, d, True)), (lambda o, d: cast(tracer, o, d, False)), scene


def bench_scene(name, positions, faces, count, repeats, rng):
    import embreex.mesh_construction as mesh_construction
    import embreex.rtcore_scene as rtcore_scene

    from inei.geometry.bvh import BVH

    print(f"\n{name}: {len(faces):,} triangles, {count:,} rays")
    BVH.build(positions, faces)  # compile
    build_numba, _, bvh = best_of(repeats, lambda: BVH.build(positions, faces))

    def embree_build():
        scene = rtcore_scene.EmbreeScene()
        mesh_construction.TriangleMesh(scene, positions[faces].astype(np.float32))
        return scene

    build_embree, _, embree = best_of(repeats, embree_build)
    closest_c, occluded_c, keep_alive = embree_from_numba(positions, faces)
    print(f"  build: numba BVH {build_numba * 1e3:8.1f} ms ({bvh.node_count:,} nodes), "
          f"Embree (embreex) {build_embree * 1e3:8.1f} ms")
    for kind, (origins, directions) in (("camera", camera_rays(positions, count)),
                                        ("bounce", bounce_rays(positions, faces, count, rng))):
        n = len(origins)
        o32, d32 = origins.astype(np.float32), directions.astype(np.float32)
        bvh.intersect(origins[:10], directions[:10])  # compile outside the timing
        bvh.occluded(origins[:10], directions[:10])
        closest_c(origins[:10], directions[:10])
        occluded_c(origins[:10], directions[:10])
        embree.run(o32[:10], d32[:10], output=1)
        rows = {
            "numba BVH": (best_of(repeats, lambda: bvh.intersect(origins, directions)),
                          best_of(repeats, lambda: bvh.occluded(origins, directions, np.inf))),
            "Embree from numba": (best_of(repeats, lambda: closest_c(origins, directions)),
                                  best_of(repeats, lambda: occluded_c(origins, directions))),
            "embreex run": (best_of(repeats, lambda: embree.run(o32, d32, output=1)),
                            best_of(repeats, lambda: embree.run(o32, d32))),
        }
        face_numba = rows["numba BVH"][0][2][1]
        face_embree = rows["embreex run"][0][2]["primID"]
        agree = np.mean((face_numba >= 0) == (face_embree >= 0))
        print(f"  {kind} rays ({n:,}, {agree * 100:.3f}% agree on hit/miss), Mrays per wall s | per CPU s:")
        for label, (closest, anyhit) in rows.items():
            print(f"    {label:18s} closest {n / closest[0] / 1e6:6.2f} | {n / closest[1] / 1e6:6.2f}"
                  f"   any {n / anyhit[0] / 1e6:6.2f} | {n / anyhit[1] / 1e6:6.2f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rays", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    import numba

    print(f"numba threads: {numba.get_num_threads()}")
    rng = np.random.default_rng(0)
    bench_scene("Cornell box", *load_triangles(CORNELL), args.rays, args.repeats, rng)
    bench_scene("Stanford bunny, subdivided", *bunny_million(), args.rays, args.repeats, rng)


if __name__ == "__main__":
    main()
