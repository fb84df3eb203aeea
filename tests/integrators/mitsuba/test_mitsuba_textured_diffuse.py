"""A textured diffuse (the path tracer's textures) against Mitsuba 3's ``bitmap`` on ``diffuse``.

The glTF-metal validation scene with its spheres and ground diffuse, and the ground's K_diff a
checkerboard PNG (sRGB, bilinear, repeated twice across the plane): the sky and the rect light
light it directly, the spheres' undersides see it. A wrong UV orientation, a missing sRGB
decode or a texel off by one would move whole regions.
"""
from dataclasses import replace

import numpy as np
import pytest

from inei.io.images import write_png
from inei.io.textures import read_texture
from inei.materials import Material, MaterialTextures, TextureRef

from tests.oracles.mitsuba.harness import Budget, assert_agree, inei_passes, load, mitsuba_passes

pytestmark = [pytest.mark.oracle, pytest.mark.slow]

INEI = Budget(passes=16, spp=32)
MITSUBA = Budget(passes=16, spp=128)
CHECKER = [(230, 60, 40), (30, 120, 220), (250, 220, 60), (40, 170, 80)]   # sRGB colours of the squares


def checker_png(path, squares=4, texels_per_square=8):
    index = np.arange(squares * texels_per_square) // texels_per_square
    colour = (index[:, None] + 2 * index[None, :]) % len(CHECKER)
    pixels = np.array(CHECKER, np.uint8)[colour]
    pixels[0, 0] = (255, 255, 255)   # one marked texel: the image is neither symmetric nor periodic
    write_png(path, pixels / 255.0, encoding="clamp")
    return path


def test_path_tracer_matches_mitsuba(tmp_path):
    image = checker_png(tmp_path / "checker.png")
    ref = TextureRef(str(image), image=read_texture(image, "srgb"))
    scene = load("gltf_metal")

    def textured(material):
        if material.name == "ground":
            return Material(name="ground", diffuse=(1, 1, 1), specular=(0, 0, 0),
                            textures=MaterialTextures(diffuse=ref))
        return material

    scene.objects = [replace(o, mesh=replace(o.mesh, materials=[textured(m) for m in o.mesh.materials]))
                     for o in scene.objects]
    plane = scene.objects[-1].mesh
    scene.objects[-1] = replace(scene.objects[-1], mesh=replace(plane, uvs=plane.uvs * 2.0))
    assert_agree("textured_diffuse", inei_passes(scene, INEI), mitsuba_passes(scene, MITSUBA))
