"""Environment maps: inei's lookup is Mitsuba's, and a lit scene agrees within noise.

The frame (y up, u = atan2(x, −z)/2π, v = acos(y)/π, texel centres, bilinear filtering,
rotation about +y) is checked texel for texel against Mitsuba's own ``envmap.eval`` on a
random map, where any flip, shift by half a texel or turn would show, and on the real HDR
the render test uses (which also checks that both read the RGBE file to the same floats).
"""
import numpy as np
import pytest

from tests.oracles.mitsuba.harness import Budget, assert_agree, inei_passes, load, mitsuba_passes
from tests.oracles.mitsuba.mitsuba_oracle import envmap_to_world, mitsuba
from tests.paths import ASSETS

pytestmark = pytest.mark.oracle

INEI = Budget(passes=16, spp=64)
MITSUBA = Budget(passes=16, spp=128)
GARDEN = ASSETS / "gltf-render-fidelity/public/env_maps/chinese_garden_1k.hdr"
LOOKUP_TOLERANCE = 1e-5  # relative, on a map of smooth contrast
# Mitsuba finds (u, v) in float32: ~1e-4 of a texel, times the contrast of neighbouring texels
# of a real HDR (up to 78848 against ~0.02 here), gives up to ~2e-4 relative.
HDR_LOOKUP_TOLERANCE = 1e-3


def random_directions(count, seed=0):
    d = np.random.default_rng(seed).normal(size=(count, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def inei_lookup(path, rotation, directions):
    from inei.io.envmap import read_envmap
    from inei.lights import EnvironmentMap, envmap, pack_lights

    lights = pack_lights([EnvironmentMap(str(path), 1.0, rotation, read_envmap(str(path)))])
    return np.array([envmap.radiance(lights, 0, tuple(d)) for d in directions])


def mitsuba_lookup(path, rotation, directions):
    mi = mitsuba()
    import drjit as dr

    emitter = mi.load_dict({"type": "envmap", "filename": str(path), "to_world": envmap_to_world(rotation)})
    interaction = dr.zeros(mi.SurfaceInteraction3f, len(directions))
    interaction.wi = mi.Vector3f(*(-directions.T))  # wi points back along the escaping ray
    return np.asarray(emitter.eval(interaction), dtype=np.float64).reshape(3, len(directions)).T  # Color3f: (3, N)


@pytest.fixture(scope="module")
def random_map(tmp_path_factory):
    from inei.io.images import write_exr

    path = tmp_path_factory.mktemp("envmap") / "random.exr"
    write_exr(path, np.random.default_rng(1).random((8, 16, 3)).astype(np.float32) + 0.05)
    return path


@pytest.mark.parametrize("rotation", [0.0, 40.0, -115.0])
def test_lookup_matches_mitsuba_texel_for_texel(random_map, rotation):
    axes = np.array([[1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, 0, -1]], float)  # not ±y: u is arbitrary at a pole
    directions = np.concatenate([random_directions(3000), axes])
    ours, theirs = inei_lookup(random_map, rotation, directions), mitsuba_lookup(random_map, rotation, directions)
    assert np.allclose(ours, theirs, rtol=LOOKUP_TOLERANCE, atol=1e-6), np.abs(ours - theirs).max()


def test_lookup_of_the_real_hdr_matches_mitsuba():
    directions = random_directions(3000, seed=2)
    ours, theirs = inei_lookup(GARDEN, 40.0, directions), mitsuba_lookup(GARDEN, 40.0, directions)
    assert np.allclose(ours, theirs, rtol=HDR_LOOKUP_TOLERANCE, atol=1e-6), np.abs(ours - theirs).max()


@pytest.mark.slow
def test_path_tracer_matches_mitsuba():
    scene = load("envmap")
    assert_agree("envmap", inei_passes(scene, INEI), mitsuba_passes(scene, MITSUBA))
