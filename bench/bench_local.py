"""The local model against Mesa llvmpipe (GLSL Blinn-Phong through moderngl), side by side.

Issue 2's scene: 1024×1024, a UV sphere of about 100k triangles filling most of the frame,
8 point lights with attenuation, 1 sample per pixel. Both renderers run in this one process,
alternating, so they see the same machine load. Printed:

- a full frame (inei: visibility + shading; llvmpipe: draw + glFinish, and + readback),
- re-shading with geometry and camera unchanged (inei: cached visibility, lights edited),
- the ratios inei / llvmpipe (targets: full frame ≤ 0.5, re-shade ≤ 0.2),
- the largest pixel difference between the two images (interior pixels),
- with ``--scaling``: time against triangle count, light count and resolution,
- with ``--cold-start``: a fresh process rendering a small scene, with and without numba's cache.

Run: ``python bench/bench_local.py [--frames 15] [--scaling] [--cold-start]``.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe  # noqa: E402
from peers.moderngl_blinn import benchmark_scene, peer_for, time_frames  # noqa: E402

from inei.geometry.mesh import TriangleMesh  # noqa: E402
from inei.integrators.local import LocalRenderer  # noqa: E402
from inei.scene.build import RenderSettings, Scene, SceneObject  # noqa: E402

FULL_FRAME_TARGET = 0.5
RESHADE_TARGET = 0.2


def inei_scene(bench) -> Scene:
    mesh = TriangleMesh(bench.positions, bench.faces, bench.normals, materials=[bench.material], name="sphere")
    settings = RenderSettings(global_ambient=tuple(bench.global_ambient), background=tuple(bench.background),
                              specular="blinn")
    return Scene(camera=bench.camera, settings=settings, lights=list(bench.lights), objects=[SceneObject(mesh)])


def median_ms(function, frames: int, warmup: int = 2) -> float:
    for _ in range(warmup):
        function()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        function()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def edited_lights(lights):
    """The same lights, recoloured: what an interactive edit does."""
    return [replace(light, diffuse=tuple(0.9 * np.asarray(light.diffuse))) for light in lights]


def measure(triangles=100_000, resolution=1024, lights=8, frames=15, context=None, check=False):
    bench = benchmark_scene(triangles, resolution, lights)
    scene = inei_scene(bench)
    peer = peer_for(bench, context)
    peer_times = time_frames(peer, frames=frames)
    full_ms = median_ms(lambda: LocalRenderer(scene).render(), frames)
    renderer = LocalRenderer(scene)
    new_lights = edited_lights(scene.lights)
    reshade_ms = median_ms(lambda: renderer.render(lights=new_lights), frames)
    row = dict(triangles=bench.triangle_count, resolution=resolution, lights=lights,
               peer_draw_ms=peer_times.median_draw_ms, peer_frame_ms=peer_times.median_frame_ms,
               full_ms=full_ms, reshade_ms=reshade_ms)
    if check:
        ours = renderer.render().image
        theirs = peer.render()
        covered = np.ones(ours.shape[:2], bool)
        covered[1:-1, 1:-1] = False  # compare interior pixels only: silhouettes rasterise differently
        inside = (ours.sum(axis=2) > 0) & (theirs.sum(axis=2) > 0)
        inside[:, :] &= np.roll(inside, 1, 0) & np.roll(inside, -1, 0) & np.roll(inside, 1, 1) & np.roll(inside, -1, 1)
        row["max_difference"] = float(np.abs(ours - theirs)[inside].max())
    peer.release()
    return row


def print_row(row):
    print(f"{row['triangles']:>9,d} tris {row['resolution']:>5d}² {row['lights']:>3d} lights | "
          f"llvmpipe draw {row['peer_draw_ms']:7.1f} ms (+readback {row['peer_frame_ms']:7.1f}) | "
          f"inei full {row['full_ms']:7.1f} ms ({row['full_ms'] / row['peer_draw_ms']:.2f}×) "
          f"re-shade {row['reshade_ms']:6.1f} ms ({row['reshade_ms'] / row['peer_draw_ms']:.2f}×)", flush=True)


COLD_START_SCRIPT = """
import time; start = time.perf_counter()
import inei
result = inei.render("{scene}", width=256, height=256)
print(f"{{time.perf_counter() - start:.2f}}")
"""


def cold_start(scene: Path) -> tuple[float, float]:
    """Seconds for a fresh process to render a small scene: empty numba cache, then warm cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        run = lambda: float(subprocess.run([sys.executable, "-c", COLD_START_SCRIPT.format(scene=scene)],  # noqa: E731
                                           env=env, capture_output=True, text=True, check=True).stdout.split()[-1])
        return run(), run()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=15)
    parser.add_argument("--scaling", action="store_true", help="also sweep triangles, lights and resolution")
    parser.add_argument("--cold-start", action="store_true", help="also time a fresh process")
    args = parser.parse_args(argv)
    print(f"{describe()}; load average before: {os.getloadavg()[0]:.2f}")
    row = measure(frames=args.frames, check=True)
    print_row(row)
    print(f"largest interior pixel difference inei vs llvmpipe: {row['max_difference']:.2e}")
    full, reshade = row["full_ms"] / row["peer_draw_ms"], row["reshade_ms"] / row["peer_draw_ms"]
    print(f"full frame ratio {full:.2f} (target ≤ {FULL_FRAME_TARGET}), "
          f"re-shade ratio {reshade:.2f} (target ≤ {RESHADE_TARGET})")
    if args.scaling:
        print("\ntriangles:")
        for triangles in (10_000, 100_000, 1_000_000):
            print_row(measure(triangles=triangles, frames=max(args.frames // 2, 3)))
        print("\nlights:")
        for lights in (1, 8, 64):
            print_row(measure(lights=lights, frames=max(args.frames // 2, 3)))
        print("\nresolution:")
        for resolution in (256, 512, 1024, 2048):
            print_row(measure(resolution=resolution, frames=max(args.frames // 2, 3)))
    if args.cold_start:
        scene = Path(__file__).resolve().parents[1] / "examples" / "diffuse_only.toml"
        empty, warm = cold_start(scene)
        print(f"\ncold start (import + 256² render of {scene.name}): empty numba cache {empty:.2f} s, "
              f"warm cache {warm:.2f} s")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
