"""Textured scenes for the renderers' tests, their golden images and path-traced references.

The models are Keenan Crane's Spot (public domain, in the shared assets) with its texture
through ``map_Kd``, and Khronos' BoxTextured glTF sample. The local model's goldens are EXR
images; the path tracer's references are the per-pixel means and variances of
``REFERENCE_PASSES`` passes of ``REFERENCE_SPP`` samples, which the tests' fewer passes meet in
region Z-tests (``tests/oracles/mitsuba/stats.py``). Regenerate them after an intended change
with ``python -m tests.integrators.textured`` and say why in the commit message.
"""
from __future__ import annotations

from pathlib import Path

from tests.paths import ASSETS, ROOT

SPOT = ASSETS / "common-3d-test-models" / "data"
SPOT_OBJ = SPOT / "spot.obj"
SPOT_TEXTURE = SPOT / "extracted" / "spot" / "spot_texture.png"
GOLDEN = ROOT / "tests" / "data" / "golden" / "textured_spot.exr"
GOLDEN_SETTINGS = dict(width=64, height=64, spp=4)

SPOT_MTL = """newmtl spot
Ka 0.2 0.2 0.2
Kd 1 1 1
Ks 0.3 0.3 0.3
Ns 30
map_Kd {texture}
"""
SPOT_SCENE = """[camera]
position = [2.2, 0.8, 2.2]
look_at = [0, 0.1, 0]
fov = 35
resolution = [64, 64]

[render]
global_ambient = 0.2

[[lights]]
type = "directional"
direction = [-0.5, -0.6, -0.7]

[[objects]]
mesh = "spot.obj"
"""


def write_spot_scene(folder: Path, texture: str = str(SPOT_TEXTURE)) -> Path:
    """Spot's OBJ with an MTL that names ``texture`` as map_Kd, and a scene file, in ``folder``."""
    folder = Path(folder)
    (folder / "spot.obj").write_text("mtllib spot.mtl\nusemtl spot\n" + SPOT_OBJ.read_text())
    (folder / "spot.mtl").write_text(SPOT_MTL.format(texture=texture))
    scene = folder / "spot.toml"
    scene.write_text(SPOT_SCENE)
    return scene


def render_spot(folder: Path):
    import inei

    return inei.render(write_spot_scene(folder), **GOLDEN_SETTINGS).image




# --- the textured glTF model, and path-traced references of both ------------------------------

BOX_TEXTURED = ASSETS / "assimp" / "test" / "models" / "glTF2" / "BoxTextured-glTF" / "BoxTextured.gltf"
GLTF_GOLDEN = ROOT / "tests" / "data" / "golden" / "textured_box_gltf.exr"
GLTF_GOLDEN_SETTINGS = dict(width=48, height=48, spp=4)
PATH_REFERENCE_DIR = ROOT / "tests" / "data" / "golden"
PATH_SETTINGS = dict(integrator="path", width=32, height=32, max_depth=4)
REFERENCE_PASSES, REFERENCE_SPP = 8, 128     # the stored references: 1024 samples per pixel in all
TEST_PASSES, TEST_SPP = 4, 16


def render_box_gltf():
    """BoxTextured (Khronos' sample, as assimp's tests carry it) as a whole glTF scene, local model."""
    import inei
    from inei.io.gltf import load_gltf_scene

    return inei.render(load_gltf_scene(BOX_TEXTURED), **GLTF_GOLDEN_SETTINGS).image


def _spot_scene(folder: Path):
    import inei

    return inei.load_scene(write_spot_scene(folder))


def _box_scene(folder: Path):
    from inei.io.gltf import load_gltf_scene

    return load_gltf_scene(BOX_TEXTURED)


PATH_REFERENCES = {"textured_spot_path": _spot_scene, "textured_box_gltf_path": _box_scene}


def _without_textures(scene):
    from dataclasses import replace

    from inei.materials import MaterialTextures

    objects = [replace(o, mesh=replace(o.mesh, materials=[m.with_(textures=MaterialTextures())
                                                          for m in o.mesh.materials])) for o in scene.objects]
    return replace(scene, objects=objects)


def path_passes(name: str, folder: Path, passes: int, spp: int, strip_textures: bool = False):
    """(passes, H, W, 3) path-traced renders of model ``name`` with independent seeds."""
    import numpy as np

    import inei

    scene = PATH_REFERENCES[name](Path(folder))
    if strip_textures:
        scene = _without_textures(scene)
    return np.stack([inei.render(scene, spp=spp, seed=1000 * k + spp, **PATH_SETTINGS).image
                     for k in range(passes)]).astype(np.float64)


def read_path_reference(name: str):
    """The stored :class:`~tests.oracles.mitsuba.stats.PassStatistics` of model ``name``."""
    import numpy as np

    from tests.oracles.mitsuba.stats import PassStatistics

    with np.load(PATH_REFERENCE_DIR / f"{name}.npz") as data:
        return PassStatistics(mean=data["mean"], variance=data["variance"], passes=int(data["passes"]),
                              image_mean_variance=float(data["image_mean_variance"]))


def write_references():
    """Every golden image and reference of this module."""
    import tempfile

    import numpy as np

    from inei.io.images import write_exr
    from tests.oracles.mitsuba.stats import pass_statistics

    with tempfile.TemporaryDirectory() as folder:
        write_exr(GOLDEN, render_spot(Path(folder)))
        print(f"wrote {GOLDEN}")
        write_exr(GLTF_GOLDEN, render_box_gltf())
        print(f"wrote {GLTF_GOLDEN}")
        for name in PATH_REFERENCES:
            stats = pass_statistics(path_passes(name, Path(folder), REFERENCE_PASSES, REFERENCE_SPP))
            target = PATH_REFERENCE_DIR / f"{name}.npz"
            np.savez_compressed(target, mean=stats.mean, variance=stats.variance, passes=stats.passes,
                                image_mean_variance=stats.image_mean_variance)
            print(f"wrote {target}")


if __name__ == "__main__":
    write_references()
