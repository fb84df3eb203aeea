"""What textures cost the local model (not a test).

Keenan Crane's Spot (5,856 triangles) with its 1024² texture as ``map_Kd``, framed to fill
most of the image, one directional light. Prints the best and median wall time (ms) of

- decoding the texture and building its mipmaps (``io.textures.read_texture``);
- the samples' UVs and ray-differential footprints (cached with the G-buffer after that);
- re-shading the cached G-buffer untextured (the material without ``map_Kd``) and textured
  (trilinear lookups, the per-point material rows, then the kernel);
- the texturing step alone (``LocalRenderer.textured``: lookups and material rows).

Run: ``python bench/bench_textures.py [--resolution 512] [--spp 4] [--frames 10]``; the
assets must be beside the repository (``../shared/assets``).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import inei  # noqa: E402
from inei.camera import stratified_offsets  # noqa: E402
from inei.integrators import texturing  # noqa: E402
from inei.integrators.local import LocalRenderer  # noqa: E402
from inei.io.textures import read_texture  # noqa: E402
from inei.materials import MaterialTextures  # noqa: E402
from inei.shading import kernels  # noqa: E402
from tests.integrators.textured import SPOT_TEXTURE, write_spot_scene  # noqa: E402


def timed(function, frames: int) -> tuple[float, float]:
    """(best, median) milliseconds of ``frames`` calls after one warm-up call."""
    function()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        function()
        times.append(1e3 * (time.perf_counter() - start))
    return min(times), statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=512)
    parser.add_argument("--spp", type=int, default=4)
    parser.add_argument("--frames", type=int, default=10)
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        scene = inei.load_scene(write_spot_scene(Path(folder)))
    scene = inei.api.apply_overrides(scene, width=arguments.resolution, height=arguments.resolution,
                                     spp=arguments.spp)
    renderer = LocalRenderer(scene)
    textured_materials = renderer.geometry.materials
    plain_materials = [material.with_(textures=MaterialTextures()) for material in textured_materials]
    inputs = renderer.inputs("phong", False)
    table = kernels.material_table(textured_materials)
    print(f"Spot, {arguments.resolution}² × {arguments.spp} spp: {len(inputs)} covered samples; "
          f"best / median of {arguments.frames} (ms)")
    rows = {
        "decode + mipmaps (1024²)": lambda: read_texture(SPOT_TEXTURE, "srgb"),
        "UVs and footprints": lambda: texturing.evaluation_uvs(renderer.geometry, renderer.visibility, "phong",
                                                               scene.camera, stratified_offsets(arguments.spp)),
        "re-shade, untextured": lambda: renderer.render(materials=plain_materials),
        "re-shade, textured": lambda: renderer.render(materials=textured_materials),
        "texturing step alone": lambda: renderer.textured(inputs, textured_materials, table, "phong"),
    }
    for name, function in rows.items():
        best, median = timed(function, arguments.frames)
        print(f"  {name:28s} {best:9.1f} {median:9.1f}")


if __name__ == "__main__":
    main()
