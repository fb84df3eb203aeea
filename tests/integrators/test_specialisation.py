"""Only what a scene has is compiled: the path tracer of a scene with one emissive mesh and classic
materials holds no code of textures, media, metallic-roughness rows, or analytic, local or infinite lights.

The probe compiles the path tracer for the Cornell box's tables with numba's cache turned off, so
that every helper it reaches is compiled, and typed, for the argument types it is passed (a helper
loaded from the cache brings its callees' code along without them). A helper that the kernel
reaches therefore has a signature with those table types: the emissive mesh's sampler and the
classic BSDF must have one (the probe sees what is compiled), the helpers of the families the
scene lacks must not.
"""
import numba
import numpy as np
import pytest
from numba.core import caching

import inei
from inei.integrators import hit_textures, path
from inei.integrators.packed import pack_scene
from inei.integrators.tiles import new_tile_scratch, scene_arrays
from inei.lights import dispatch, envmap, gradient_sky, mesh, point, rect, spot, sun, uniform_sky
from inei.materials import bsdf
from tests.paths import EXAMPLES


def _reaches(helper, argument_type) -> bool:
    """Whether ``helper`` has been compiled (or loaded) with an argument of ``argument_type``."""
    return any(argument_type in signature for signature in helper.signatures)


@pytest.fixture(scope="module")
def cornell_tables():
    scene = inei.load_scene(EXAMPLES / "cornell_box.toml")
    arrays = scene_arrays(pack_scene(scene))
    probe = numba.njit(_nrt=False)(path.trace_path.py_func)
    state, stack, words, floats, _ = new_tile_scratch(0)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(caching.Cache, "load_overload", lambda self, signature, target_context: None)
        patch.setattr(caching.Cache, "save_overload", lambda self, signature, data: None)
        L, _ = probe(path.path_settings(scene.settings), arrays, (0.0, 1.0, 3.4), (0.0, 0.0, -1.0), state,
                     (stack, words, floats), path.new_path_scratch(None, arrays))
    assert np.isfinite(L).all()
    return arrays, numba.typeof(arrays.lights), numba.typeof(arrays.materials)


def test_the_tables_have_none_of_the_missing_families(cornell_tables):
    arrays, _, _ = cornell_tables
    assert arrays.textures is None
    assert arrays.lights.shapes is None and arrays.lights.infinite is None and arrays.lights.local is None
    assert arrays.materials.any_microfacet is None and arrays.materials.any_medium is None


def test_the_probe_sees_what_the_kernel_compiles(cornell_tables):
    _, lights, materials = cornell_tables
    assert _reaches(mesh.sample, lights)
    assert _reaches(bsdf.eval_bsdf, materials) and _reaches(bsdf.sample_bsdf, materials)


@pytest.mark.parametrize("helper", [dispatch.intersect_shape, dispatch.shape_emission, dispatch.shape_pdf,
                                    dispatch._sample_shape, rect.sample, dispatch._sample_delta, point.sample,
                                    spot.sample, dispatch._sample_infinite, dispatch._infinite_emission,
                                    envmap.sample, sun.sample, uniform_sky.sample, gradient_sky.sample],
                         ids=lambda helper: f"{helper.py_func.__module__}.{helper.py_func.__name__}")
def test_no_light_family_the_scene_lacks_is_compiled(cornell_tables, helper):
    _, lights, _ = cornell_tables
    assert not _reaches(helper, lights)


@pytest.mark.parametrize("helper", [bsdf.eval_metallic_roughness, bsdf.sample_metallic_roughness,
                                    hit_textures.textured_material, hit_textures.occluded_through_cut_outs],
                         ids=lambda helper: helper.py_func.__name__)
def test_no_material_feature_the_scene_lacks_is_compiled(cornell_tables, helper):
    arrays, _, materials = cornell_tables
    assert not _reaches(helper, materials) and not _reaches(helper, numba.typeof(arrays))
