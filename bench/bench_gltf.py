"""Load time of a textured glTF model of about 1M triangles: inei's loader against trimesh's.

Builds the model once (a subdivided sphere with normals, UVs and a 1024² PNG base-colour
texture, written by inei's own glTF writer), then times ``inei.io.gltf.read_gltf`` and
``trimesh.load`` on the same .glb and prints both and their ratio.

    python bench/bench_gltf.py [--triangles 1000000] [--repeats 3]
"""
from __future__ import annotations

import argparse
import io
import tempfile
import time
from pathlib import Path

import numpy as np


def build_model(folder: Path, triangles: int) -> Path:
    """A UV sphere of about ``triangles`` triangles with a checker texture, as .glb."""
    import pygltflib
    from PIL import Image

    from inei.geometry import primitives
    from inei.io.gltf_writer import scene_document
    from inei.camera import Camera
    from inei.materials import Material
    from inei.scene.build import RenderSettings, Scene, SceneObject

    rings = int(np.sqrt(triangles / 2))
    mesh = primitives.sphere(segments=rings, rings=rings)
    if mesh.uvs is None:   # spherical UVs
        p = mesh.positions / np.linalg.norm(mesh.positions, axis=1, keepdims=True)
        mesh.uvs = np.stack([np.arctan2(p[:, 2], p[:, 0]) / (2 * np.pi) + 0.5, np.arccos(p[:, 1]) / np.pi], axis=1)
    mesh.materials = [Material()]
    scene = Scene(camera=Camera(), settings=RenderSettings(), objects=[SceneObject(mesh)])
    document, data = scene_document(scene)
    checker = ((np.indices((1024, 1024)).sum(axis=0) // 64) % 2 * 255).astype(np.uint8)
    png = io.BytesIO()
    Image.fromarray(np.stack([checker] * 3, axis=-1)).save(png, format="PNG")
    image = png.getvalue()
    offset = (len(data) + 3) // 4 * 4
    data = data + bytes(offset - len(data)) + image
    document["bufferViews"].append({"buffer": 0, "byteOffset": offset, "byteLength": len(image)})
    document["buffers"][0]["byteLength"] = len(data)
    document["images"] = [{"bufferView": len(document["bufferViews"]) - 1, "mimeType": "image/png"}]
    document["samplers"] = [{"magFilter": 9729, "minFilter": 9987}]
    document["textures"] = [{"source": 0, "sampler": 0}]
    document["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    gltf = pygltflib.GLTF2.from_dict(document)
    gltf.set_binary_blob(data)
    path = folder / "model.glb"
    gltf.save_binary(str(path))
    return path, len(mesh.faces)


def best_of(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--triangles", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    import trimesh

    from inei.io.gltf import read_gltf

    with tempfile.TemporaryDirectory() as folder:
        path, faces = build_model(Path(folder), args.triangles)
        inei_seconds = best_of(lambda: read_gltf(path), args.repeats)
        trimesh_seconds = best_of(lambda: trimesh.load(path, force="scene"), args.repeats)
        print(f"model: {faces} triangles, {path.stat().st_size / 1e6:.1f} MB .glb with a 1024x1024 PNG texture")
        print(f"inei.io.gltf.read_gltf  {inei_seconds:8.3f} s")
        print(f"trimesh.load            {trimesh_seconds:8.3f} s")
        print(f"ratio inei / trimesh    {inei_seconds / trimesh_seconds:8.2f}")


if __name__ == "__main__":
    main()
