"""Textured scenes for the local model's tests, and the textured golden image.

The golden image is Keenan Crane's Spot (public domain, in the shared assets) with its
texture through ``map_Kd``. Regenerate it after an intended change with
``python -m tests.integrators.textured`` and say why in the commit message.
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


def main():
    import tempfile

    from inei.io.images import write_exr

    with tempfile.TemporaryDirectory() as folder:
        write_exr(GOLDEN, render_spot(Path(folder)))
    print(f"wrote {GOLDEN}")


if __name__ == "__main__":
    main()
