"""Timings of the local model's kernels at the benchmark size (not a test).

Issue 2's scene (``peers.moderngl_blinn.benchmark_scene``): 1024×1024, a UV sphere of about
100k triangles filling most of the frame, 8 attenuated point lights, 1 sample per pixel.
Prints the best and median wall time (ms) of

- primary visibility by rasterisation (z-buffer + exact ray hits) and by Embree
  (one ``run`` call, and chunks over a thread pool), plus Embree's scene build;
- the G-buffer helpers (hit points, interpolated normals, back-facing);
- shading the covered samples: the beauty kernel and the kernel with every term (AOVs);
- a whole frame from these parts alone (visibility, G-buffer, shading, and the colours
  scattered into an image over the background), the integrator's work without its extras.

Run: ``python bench/local_kernels.py [--frames 10] [--triangles 100000] [--resolution 1024] [--lights 8]``.
Other load on the machine shows up in the medians; the best times are the kernels' own.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peers.moderngl_blinn import BENCH_GLOBAL_AMBIENT, benchmark_scene  # noqa: E402

from inei.geometry import raster, visibility  # noqa: E402
from inei.shading import kernels  # noqa: E402


def timed(function, frames: int, warmup: int = 1):
    """(best, median) wall milliseconds of ``function()`` over ``frames`` calls, and its last result."""
    for _ in range(warmup):
        result = function()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        result = function()
        times.append((time.perf_counter() - start) * 1e3)
    return min(times), statistics.median(times), result


def report(name: str, best: float, median: float) -> None:
    print(f"  {name:<40s} best {best:8.2f} ms   median {median:8.2f} ms")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--triangles", type=int, default=100_000)
    parser.add_argument("--resolution", type=int, default=1024)
    parser.add_argument("--lights", type=int, default=8)
    args = parser.parse_args(argv)

    scene = benchmark_scene(args.triangles, args.resolution, args.lights)
    positions, faces, camera = scene.positions, scene.faces, scene.camera
    print(f"{len(faces)} triangles, {camera.width}×{camera.height}, {len(scene.lights)} lights, 1 spp")

    print("visibility")
    best, median, hits = timed(lambda: visibility.primary_hits(positions, faces, camera), args.frames)
    report("raster (z-buffer + exact hits)", best, median)
    best, median, face_id = timed(lambda: raster.rasterize(positions, faces, camera), args.frames)
    report("  of which the z-buffer", best, median)
    best, median, caster = timed(lambda: visibility.RayCaster(positions, faces), 3, warmup=0)
    report("embree scene build", best, median)
    directions = camera.ray_directions().reshape(-1, 3)
    best, median, _ = timed(lambda: caster.intersect(camera.position, directions), max(3, args.frames // 2))
    report(f"embree, chunks on {caster.threads} threads", best, median)
    single = visibility.RayCaster(positions, faces, threads=1)
    single.intersect(camera.position, directions[:1000])
    best, median, _ = timed(lambda: single.intersect(camera.position, directions), 3)
    report("embree, one run call", best, median)
    embree = visibility.primary_hits(positions, faces, camera, method="embree")
    agreement = float((embree.face_id == hits.face_id).mean())
    print(f"  raster and embree agree on {100 * agreement:.3f}% of the samples")

    print("G-buffer")
    index = hits.covered()
    best, median, points = timed(lambda: visibility.hit_points(hits, positions, faces, index), args.frames)
    report(f"hit points ({len(index)} samples)", best, median)
    best, median, normals = timed(lambda: visibility.interpolate_normals(hits, scene.normals, faces, index),
                                  args.frames)
    report("interpolated normals", best, median)
    best, median, back = timed(lambda: visibility.back_facing(hits, positions, faces, points, camera.position, index),
                               args.frames)
    report("back facing", best, median)

    print("shading")
    gbuffer = kernels.GBuffer(points, normals, np.zeros(len(index), np.int32), back)
    lights = kernels.light_table(scene.lights)
    materials = kernels.material_table([scene.material])
    settings = kernels.ShadingSettings(specular="blinn", global_ambient=BENCH_GLOBAL_AMBIENT)
    out = np.empty((len(index), 3), np.float32)
    best, median, _ = timed(lambda: kernels.shade_gbuffer(gbuffer, camera.position, lights, materials, settings,
                                                          out=out), args.frames)
    report("beauty (re-shading a cached G-buffer)", best, median)
    best, median, _ = timed(lambda: kernels.shade_gbuffer(
        gbuffer, camera.position, kernels.light_table(scene.lights),
        kernels.material_table([scene.material]), settings), args.frames)
    report("beauty, packing the tables each call", best, median)
    best, median, _ = timed(lambda: kernels.shade_points_with_aovs(
        gbuffer.points, gbuffer.normals, gbuffer.material_ids, gbuffer.back_facing, camera.position, lights,
        materials, settings), max(3, args.frames // 2))
    report("beauty and every term (AOVs)", best, median)

    print("a frame from these parts")
    material_ids = np.zeros(len(index), np.int32)

    def frame():
        hits = visibility.primary_hits(positions, faces, camera)
        index = hits.covered()
        points = visibility.hit_points(hits, positions, faces, index)
        normals = visibility.interpolate_normals(hits, scene.normals, faces, index)
        back = visibility.back_facing(hits, positions, faces, points, camera.position, index)
        colours = kernels.shade_points(points, normals, material_ids[:len(index)], back, camera.position,
                                       kernels.light_table(scene.lights), materials, settings)
        image = np.empty((camera.height * camera.width, 3), np.float32)
        image[:] = scene.background
        image[index] = colours
        return image.reshape(camera.height, camera.width, 3)

    best, median, _ = timed(frame, args.frames)
    report("visibility + G-buffer + shading + image", best, median)


if __name__ == "__main__":
    main()
