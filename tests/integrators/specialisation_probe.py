"""Which helpers the path tracer reaches for the Cornell box's tables: run in a fresh process.

``python -m tests.integrators.specialisation_probe`` compiles the path tracer for the Cornell
box's tables with numba's cache turned off, so that every helper it reaches is compiled, and
typed, for the argument types it is passed (a helper loaded from the cache brings its callees'
code along without them; a fresh process has none loaded). It prints one JSON object: for
each helper of :data:`HELPERS`, whether it has a signature with one of the tables' types.
"""
import json

import numba
import numpy as np
from numba.core import caching

import inei
from inei.integrators import hit_textures, path
from inei.integrators.packed import pack_scene
from inei.integrators.tiles import new_tile_scratch, scene_arrays
from inei.lights import dispatch, envmap, gradient_sky, mesh, point, rect, spot, sun, uniform_sky
from inei.materials import bsdf
from tests.paths import EXAMPLES

HELPERS = {"lights": [mesh.sample, dispatch.intersect_shape, dispatch.shape_emission, dispatch.shape_pdf,
                      dispatch._sample_shape, rect.sample, dispatch._sample_delta, point.sample, spot.sample,
                      dispatch._sample_infinite, dispatch._infinite_emission, envmap.sample, sun.sample,
                      uniform_sky.sample, gradient_sky.sample],
           "materials": [bsdf.eval_bsdf, bsdf.sample_bsdf, bsdf.eval_metallic_roughness,
                         bsdf.sample_metallic_roughness],
           "scene": [hit_textures.shadow_blocked, hit_textures.occluded_through_cut_outs]}


def name(helper) -> str:
    return f"{helper.py_func.__module__}.{helper.py_func.__name__}"


def probe() -> dict:
    scene = inei.load_scene(EXAMPLES / "cornell_box.toml")
    arrays = scene_arrays(pack_scene(scene))
    caching.Cache.load_overload = lambda self, signature, target_context: None
    caching.Cache.save_overload = lambda self, signature, data: None
    trace = numba.njit(_nrt=False)(path.trace_path.py_func)
    state, stack, words, floats, _ = new_tile_scratch(0)
    L, _ = trace(path.path_settings(scene.settings), arrays, (0.0, 1.0, 3.4), (0.0, 0.0, -1.0), state,
                 (stack, words, floats), path.new_path_scratch(None, arrays))
    types = {"lights": numba.typeof(arrays.lights), "materials": numba.typeof(arrays.materials),
             "scene": numba.typeof(arrays)}
    reached = {name(helper): any(types[table] in signature for signature in helper.signatures)
               for table, helpers in HELPERS.items() for helper in helpers}
    return {"finite": bool(np.isfinite(L).all()), "textures": arrays.textures is None,
            "families": [arrays.lights.shapes is None, arrays.lights.infinite is None, arrays.lights.local is None,
                         arrays.materials.any_microfacet is None, arrays.materials.any_medium is None],
            "reached": reached}


if __name__ == "__main__":
    print(json.dumps(probe()))
