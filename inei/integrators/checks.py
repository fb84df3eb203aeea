"""What a render would leave black or ignore, found before it runs: one warning line each.

Each check looks at a built scene and the integrator it is rendered with, and warns (never
changes the scene):

- a light that the integrator does not use (area and sky lights under the local and Whitted
  models, which shine only with directional, point and spot lights);
- no light at all that the integrator uses, no emission and no global ambient term: the
  image will be black;
- most of the visible surface seen from behind under one-sided lighting (the local and
  Whitted models light only the side the normals point to; inward-wound meshes go black).

:func:`inei.api.render` calls :func:`warn_scene_problems`; the result itself (all black or
all clamped) is checked when it is saved (:mod:`inei.result`).
"""
from __future__ import annotations

import warnings
from typing import Optional

import numpy as np

from ..errors import InputWarning

LOCAL_LIGHTS_ONLY = ("local", "whitted")   # integrators that shine only scene.lights (directional, point, spot)
ONE_SIDED = ("local", "whitted")           # integrators whose settings.two_sided may be off
BACK_FACING_FRACTION = 0.5                 # "most" visible samples seen from behind
BACK_FACE_PROBE_PIXELS = 64                # the probe image's longer side (a coarse look is enough)


class SceneWarning(InputWarning):
    """A scene that renders black, or with parts the integrator ignores."""


def _warn(file: Optional[str], field: str, problem: str) -> None:
    where = f"{file}: " if file else ""
    warnings.warn(f"{where}{field}: {problem}", SceneWarning, stacklevel=4)


def ignored_lights(scene) -> list:
    """The scene's lights that ``scene.settings.integrator`` does not use."""
    integrator = scene.settings.integrator
    if integrator in LOCAL_LIGHTS_ONLY:
        return list(scene.emitters)
    return []


def _has_emission(scene) -> bool:
    return any(max(material.emission) > 0.0 for o in scene.objects for material in o.mesh.materials)


def _has_global_ambient(scene) -> bool:
    settings = scene.settings
    return max(settings.global_ambient) > 0.0 and any(
        max(material.ambient) > 0.0 for o in scene.objects for material in o.mesh.materials)


def has_no_light(scene) -> bool:
    """True when nothing the integrator uses gives light: no light, no emission, no global ambient term."""
    integrator = scene.settings.integrator
    if integrator == "ao" or not scene.objects:
        return False
    lights = list(scene.lights) + ([] if integrator in LOCAL_LIGHTS_ONLY else list(scene.emitters))
    ambient = integrator in LOCAL_LIGHTS_ONLY and _has_global_ambient(scene)
    return not lights and not _has_emission(scene) and not ambient


def back_facing_fraction(scene, pixels: int = BACK_FACE_PROBE_PIXELS) -> float:
    """The fraction of a coarse image's covered pixels whose surface is seen from behind (0 when none covered)."""
    from ..geometry import visibility
    from ..geometry.merge import merge_objects

    geometry = merge_objects(scene.objects)
    if len(geometry.faces) == 0:
        return 0.0
    camera = scene.camera
    longer = max(camera.width, camera.height)
    probe = camera.with_resolution(max(1, round(camera.width * pixels / longer)),
                                   max(1, round(camera.height * pixels / longer)))
    hits = visibility.primary_hits(geometry.positions, geometry.faces, probe)
    covered = hits.covered()
    if len(covered) == 0:
        return 0.0
    points = visibility.hit_points(hits, geometry.positions, geometry.faces, covered)   # float32, as the renderer's
    behind = visibility.seen_from_behind(geometry.positions, geometry.faces, hits.face_id.reshape(-1)[covered],
                                         points, camera.position)
    return float(np.mean(behind))


def warn_scene_problems(scene) -> None:
    """Warn, one line each, about what :func:`inei.api.render` would ignore or leave black (module docstring)."""
    file = str(scene.path) if scene.path else None
    integrator = scene.settings.integrator
    for light in ignored_lights(scene):
        _warn(file, "lights", f"a {type(light).__name__} is not used by the {integrator} integrator "
                              "(ignored; the path tracer uses it)")
    if has_no_light(scene):
        _warn(file, "lights", f"no light that the {integrator} integrator uses, no emission and no global "
                              "ambient term: the image will be black")
    if integrator in ONE_SIDED and not scene.settings.two_sided and scene.objects:
        fraction = back_facing_fraction(scene)
        if fraction > BACK_FACING_FRACTION:
            _warn(file, "objects", f"{100 * fraction:.0f}% of the visible surface is seen from behind and stays "
                                   "unlit under one-sided lighting (inward-wound faces? set render.two_sided = true)")
