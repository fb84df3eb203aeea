"""The one entry point for scripts, notebooks, the CLI, the gallery and batch jobs.

>>> import inei
>>> scene = inei.load_scene("examples/phong_vs_blinn.toml")    # doctest: +SKIP
>>> result = inei.render(scene, spp=4, specular="phong")        # doctest: +SKIP
>>> result.image.shape, result.save("phong.png")                # doctest: +SKIP
"""
from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Callable, Optional, Union

from .errors import InputError
from .result import RenderResult
from .scene.build import RenderSettings, Scene

# Overrides that are render settings, with the values each may take.
_SETTING_CHOICES = {
    "specular": ("blinn", "phong"),
    "convention": ("lecture", "opengl"),
    "shading": ("phong", "gouraud", "flat"),
    "integrator": ("local", "whitted", "path", "ao"),
    "encoding": ("auto", "clamp", "srgb"),
    "blinn_match": ("none", "rule", "fit"),
}
_POSITIVE_INTEGERS = ("spp", "width", "height")


def load_scene(path: Union[str, Path]) -> Scene:
    """Read, validate and build a TOML scene file."""
    from .io.scene_file import load_scene as load_scene_file

    return load_scene_file(path)


def apply_overrides(scene: Scene, **overrides) -> Scene:
    """A copy of ``scene`` with render overrides (``None`` values are ignored)."""
    overrides = {k: v for k, v in overrides.items() if v is not None}
    for name, value in overrides.items():
        if name in _SETTING_CHOICES and value not in _SETTING_CHOICES[name]:
            raise InputError(None, name, f"must be one of {', '.join(_SETTING_CHOICES[name])}, got {value!r}")
        if name in _POSITIVE_INTEGERS and (not isinstance(value, int) or value < 1):
            raise InputError(None, name, f"must be a positive integer, got {value!r}")
    camera = scene.camera
    width, height = overrides.pop("width", camera.width), overrides.pop("height", camera.height)
    if (width, height) != (camera.width, camera.height):
        scene = replace(scene, camera=camera.with_resolution(width, height))
    known = set(RenderSettings.__dataclass_fields__)
    unknown = set(overrides) - known
    if unknown:
        raise InputError(None, sorted(unknown)[0], "unknown render setting")
    return scene.with_settings(**overrides) if overrides else scene


def with_matched_blinn_exponents(scene: Scene) -> Scene:
    """The scene as rendered under ``settings.blinn_match`` (see :mod:`inei.shading.matching`).

    A scene always holds the file's K_shi; this resolves the match from its final settings
    (so ``specular`` and ``blinn_match`` overrides compose in any order) into a copy whose
    Blinn-Phong materials, in ``materials`` and in every object's mesh, carry the matched
    exponent. :func:`render` calls it; call it before handing a scene to an integrator directly.
    """
    from .shading.matching import NO_MATCH, match_material

    settings = scene.settings
    if settings.blinn_match == NO_MATCH:
        return scene
    matched: dict[int, object] = {}  # by identity, so objects still share their materials

    def match(material):
        if id(material) not in matched:
            matched[id(material)] = match_material(material, settings.specular, settings.blinn_match)
        return matched[id(material)]

    objects = [replace(o, mesh=replace(o.mesh, materials=[match(m) for m in o.mesh.materials])) for o in scene.objects]
    return replace(scene, objects=objects, materials={name: match(m) for name, m in scene.materials.items()})


def render(scene: Union[Scene, str, Path], *, aovs: bool = False, time_budget: Optional[float] = None,
           progress: Optional[Callable[[int, Optional[int]], None]] = None, **overrides) -> RenderResult:
    """Render a scene (or a scene file) with optional overrides of its render settings.

    Parameters
    ----------
    scene : Scene or path
        A built scene, or a TOML scene file.
    aovs : bool
        Also return the term buffers (``result.aovs``).
    time_budget : float, optional
        Seconds a progressive integrator may take (path, whitted, ao).
    progress : callable, optional
        Called as ``progress(done, total)`` while rendering.
    **overrides
        Any render setting (``spp``, ``specular``, ``convention``, ``shading``,
        ``integrator``, ``seed``, ``max_depth``, ``blinn_match`` ...) and ``width`` / ``height``.
    """
    from .integrators.settings import warn_unused_settings
    from .integrators.texturing import warn_unread_textures

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    scene = with_matched_blinn_exponents(apply_overrides(scene, **overrides))
    settings = scene.settings
    given = scene.given_settings | {k for k, v in overrides.items() if v is not None and k not in ("width", "height")}
    warn_unused_settings(settings.integrator, given, str(scene.path) if scene.path else None)
    warn_unread_textures(scene.objects, settings.integrator, str(scene.path) if scene.path else None)
    started = time.perf_counter()
    if settings.integrator == "local":
        from .integrators.local import render_local

        result = render_local(scene, aovs=aovs, progress=progress)
    else:
        from .integrators import path, whitted, ao

        integrate = {"path": path.render_path, "whitted": whitted.render_whitted, "ao": ao.render_ao}[settings.integrator]
        result = integrate(scene, spp=settings.spp, time_budget=time_budget, seed=settings.seed,
                           progress=progress, aovs=aovs)
    return RenderResult(image=result.image, aovs=result.aovs, encoding=settings.png_encoding, spp=result.spp,
                        interrupted=result.interrupted, seconds=time.perf_counter() - started)
