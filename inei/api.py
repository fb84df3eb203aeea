"""The one entry point for scripts, notebooks, the CLI, the gallery and batch jobs.

>>> import inei
>>> scene = inei.load_scene("examples/phong_vs_blinn.toml")    # doctest: +SKIP
>>> result = inei.render(scene, spp=4, specular="phong")        # doctest: +SKIP
>>> result.image.shape, result.save("phong.png")                # doctest: +SKIP
"""
from __future__ import annotations

import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Annotated, Callable, Optional, Union

import numpy as np
from pydantic import Field, Strict, TypeAdapter, ValidationError

from .budget import require
from .errors import InputError
from .result import RenderResult
from .scene.build import RenderSettings, Scene
from .scene.schema import PixelCount, RenderSpec

_PIXEL_COUNT = TypeAdapter(PixelCount)
_TIME_BUDGET = TypeAdapter(Optional[Annotated[float, Strict(), Field(gt=0, allow_inf_nan=False)]])

RENDER_BYTES_PER_PIXEL = 512
MAX_FIRST_SAMPLE = 2**62       # a split render's sample ranges start below this: numba's int64 never overflows
"""Estimated bytes per pixel of any render: the image, its float64 accumulators and the term buffers."""


def load_scene(path: Union[str, Path], root: Union[str, Path, None] = None) -> Scene:
    """Read, validate and build a TOML scene file, a glTF file (``.gltf``, ``.glb``) as a whole
    scene, or a mesh file (``.obj``, ``.ply``, ``.stl``) as its quick look.

    A mesh file gives the scene ``inei render MESH`` renders (:func:`quick_look_scene`, at
    512 × 512). ``root``: for scenes from other people, the scene file and every file it
    names (meshes, MTL libraries, textures, environment maps, glTF buffers and images) must
    resolve inside this folder, symlinks followed; ``..``, absolute paths and links out of it
    are an ``InputError``. ``None`` (the CLI) allows any path.
    """
    from .io.scene_file import load_scene as load_scene_file

    if is_mesh_file(path):
        return quick_look_scene(path, root=root)
    return load_scene_file(path, root=root)


# The quick look's default rig (docs/cli.md): a 3/4 view from above, a headlight and a key light.
QUICK_LOOK_VIEW = (1.0, 0.8, 2.5)
"""Where the quick-look camera looks from, relative to the mesh (then moved back until the mesh fills the view)."""
HEADLIGHT_COLOUR = 0.5
"""A point light at the camera: every visible face is lit, with no shadow the view can see."""
KEY_LIGHT_COLOUR = 0.6
KEY_LIGHT_FROM = (-0.5, 1.0, 0.7)
"""The key light comes from the camera's upper left, in front of the mesh: (right, up, back) in the camera's frame."""
QUICK_LOOK_AMBIENT = 0.2


def is_mesh_file(path: Union[str, Path]) -> bool:
    """True for a file that the mesh loader registry reads and that is not a scene format (glTF is a scene)."""
    from .io.meshes import MESH_LOADERS
    from .io.scene_file import GLTF_SUFFIXES

    suffix = Path(path).suffix.lower()
    return suffix in MESH_LOADERS and suffix not in GLTF_SUFFIXES


def quick_look_scene(path: Union[str, Path], width: Optional[int] = None, height: Optional[int] = None,
                     root: Union[str, Path, None] = None) -> Scene:
    """A scene that shows one mesh file: framed, lit by the default rig, with the mesh's own materials.

    The camera looks from :data:`QUICK_LOOK_VIEW` and is moved so that the mesh fills a
    ``width`` × ``height`` image (512 × 512 by default). The rig is a headlight (a point
    light at the camera, :data:`HEADLIGHT_COLOUR`) and a key light (a directional light from
    the camera's upper left, :data:`KEY_LIGHT_COLOUR`), with global ambient
    :data:`QUICK_LOOK_AMBIENT`; lighting is two-sided, so faces wound either way are lit.
    ``root`` confines the mesh file and the files it names (MTL libraries, textures) as in
    :func:`load_scene`.
    """
    from .compose import Camera, Mesh, Scene as SceneDescription
    from .io.inputs import resolve_inside
    from .lights import DirectionalLight, PointLight

    path = Path(path)
    resolve_inside(root, path, path, "mesh")
    if not path.is_file():
        raise InputError(path, "mesh", "file not found" if not path.exists() else "not a file")
    camera = Camera.look_at(QUICK_LOOK_VIEW, (0, 0, 0), resolution=(width or 512, height or 512))
    scene = SceneDescription(camera, {"global_ambient": QUICK_LOOK_AMBIENT, "two_sided": True},
                             title=f"A quick look at {path.name}", folder=path.parent, root=root)
    scene.add(Mesh.from_file(path.name)).frame()
    position, target = (np.asarray(scene.camera.get(key), float) for key in ("position", "look_at"))
    back = (position - target) / np.linalg.norm(position - target)
    right = np.cross(scene.camera.get("up"), back)
    right /= np.linalg.norm(right)
    key_from = KEY_LIGHT_FROM[0] * right + KEY_LIGHT_FROM[1] * np.cross(back, right) + KEY_LIGHT_FROM[2] * back
    scene.add(PointLight(position=tuple(position), diffuse=HEADLIGHT_COLOUR, specular=HEADLIGHT_COLOUR),
              DirectionalLight(direction=tuple(-key_from), diffuse=KEY_LIGHT_COLOUR, specular=KEY_LIGHT_COLOUR))
    return scene.build(path)


def _plain(value):
    """NumPy scalars as Python numbers, so that strict validation judges the value, not its type."""
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def _validated(adapter: TypeAdapter, value, name: str):
    try:
        return adapter.validate_python(value)
    except ValidationError as error:
        raise InputError(None, name, error.errors()[0]["msg"].removeprefix("Value error, ")) from None


def scene_description(path: Union[str, Path], root: Union[str, Path, None] = None) -> dict:
    """What a scene file sets, validated, as plain nested data (tables as dicts, arrays as lists or tuples).

    Batch jobs change keys of it and build each variant with :func:`scene_from_description`.
    ``root`` confines the file as in :func:`load_scene`.
    """
    from .io.inputs import resolve_inside
    from .io.scene_file import read_scene_spec

    resolve_inside(root, path, path, "scene")
    return read_scene_spec(path).model_dump(exclude_unset=True)


def scene_from_description(description: dict, path: Union[str, Path], root: Union[str, Path, None] = None) -> Scene:
    """Validate and build a :func:`scene_description` (perhaps changed) as the scene file ``path``.

    Files the scene names are read relative to ``path``'s folder (and, with ``root``, must
    resolve inside it); a problem is an :class:`InputError` naming ``path`` and the field,
    as for the file itself.
    """
    from pydantic import ValidationError

    from .io.scene_file import SceneFolder, validation_error_line
    from .scene.build import build_scene
    from .scene.schema import SceneSpec

    path = Path(path)
    try:
        spec = SceneSpec.model_validate(description)
    except ValidationError as error:
        raise validation_error_line(path, error) from None
    return build_scene(spec, SceneFolder(path.parent, root), path)


def apply_overrides(scene: Scene, **overrides) -> Scene:
    """A copy of ``scene`` with render overrides (``None`` values are ignored).

    Overrides go through the scene file's own validation (:class:`inei.scene.schema.RenderSpec`
    and the camera's resolution), so they take the same values with the same bounds.

    Raises
    ------
    InputError
        ``(None, setting, problem)`` for an unknown setting or a value the file would refuse.
    """
    from .io.scene_file import validation_error_line

    overrides = {k: _plain(v) for k, v in overrides.items() if v is not None}
    camera = scene.camera
    width, height = overrides.pop("width", camera.width), overrides.pop("height", camera.height)
    if (width, height) != (camera.width, camera.height):
        width, height = (_validated(_PIXEL_COUNT, v, name) for v, name in ((width, "width"), (height, "height")))
        scene = replace(scene, camera=camera.with_resolution(width, height))
    unknown = set(overrides) - set(RenderSettings.__dataclass_fields__)
    if unknown:
        raise InputError(None, sorted(unknown)[0], "unknown render setting")
    if not overrides:
        return scene
    try:
        spec = RenderSpec.model_validate({**asdict(scene.settings), **overrides})
    except ValidationError as error:
        raise validation_error_line(None, error) from None
    return scene.with_settings(**{name: getattr(spec, name) for name in overrides})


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
           progress: Optional[Callable[[int, Optional[int]], None]] = None, root: Union[str, Path, None] = None,
           first_sample: int = 0, denoise: bool = False, **overrides) -> RenderResult:
    """Render a scene (or a scene file) with optional overrides of its render settings.

    Parameters
    ----------
    scene : Scene, inei.Scene or path
        A built scene, a scene written in Python (:class:`inei.Scene`), or a TOML scene file.
    aovs : bool
        Also return the term buffers (``result.aovs``).
    time_budget : float, optional
        Seconds a progressive integrator may take (path, whitted, ao): finite and > 0.
    progress : callable, optional
        Called as ``progress(done, total)`` while rendering.
    root : path, optional
        For a scene file: confine it and what it names to this folder (:func:`load_scene`).
    first_sample : int
        Progressive integrators take samples ``first_sample`` … ``first_sample + spp − 1`` of
        every pixel; ``count × image`` of disjoint ranges add up to the render of their union.
    denoise : bool
        A denoised preview (:mod:`inei.denoise`, Open Image Denoise guided by the albedo and
        normal term buffers): ``result.image`` is denoised and ``result.aovs["raw"]`` is the
        image as rendered, which equal-error comparisons use.
    **overrides
        Any render setting (``spp``, ``specular``, ``convention``, ``shading``,
        ``integrator``, ``seed``, ``max_depth``, ``blinn_match`` ...) and ``width`` / ``height``.
    """
    from .integrators.checks import warn_scene_problems
    from .integrators.settings import warn_unused_settings
    from .integrators.texturing import warn_unread_textures

    time_budget = _validated(_TIME_BUDGET, _plain(time_budget), "time_budget")
    if isinstance(first_sample, bool) or not isinstance(first_sample, int) or not 0 <= first_sample <= MAX_FIRST_SAMPLE:
        raise InputError(None, "first_sample", f"must be an integer in [0, {MAX_FIRST_SAMPLE}], got {first_sample!r}")
    if denoise:
        from .denoise import DenoiserUnavailable, available

        if not available():   # before the render, not after it
            raise DenoiserUnavailable("denoise=True needs Open Image Denoise: pip install pyoidn (or inei[denoise])")
    from .compose import Scene as SceneDescription

    if isinstance(scene, SceneDescription):
        scene = scene.build()
    elif not isinstance(scene, Scene):
        scene = load_scene(scene, root=root)
    scene = with_matched_blinn_exponents(apply_overrides(scene, **overrides))
    settings = scene.settings
    width, height = scene.camera.width, scene.camera.height
    require(width * height * RENDER_BYTES_PER_PIXEL, f"a {width} x {height} image", scene.path, "camera.resolution")
    given = scene.given_settings | {k for k, v in overrides.items() if v is not None and k not in ("width", "height")}
    warn_unused_settings(settings.integrator, given, str(scene.path) if scene.path else None)
    warn_unread_textures(scene.objects, settings.integrator, str(scene.path) if scene.path else None)
    if settings.integrator == "local":
        from .integrators.local import compile_shading_aside

        compile_shading_aside(scene)   # before the back-face check below rasterises (LocalRenderer does it too)
    warn_scene_problems(scene)
    started = time.perf_counter()
    if settings.integrator == "local":
        from .integrators.local import render_local

        if first_sample != 0:
            raise InputError(None, "first_sample", "only the whitted, path and ao integrators take sample ranges")
        result = render_local(scene, aovs=aovs or denoise, progress=progress)
    else:
        from .integrators import path, whitted, ao

        integrate = {"path": path.render_path, "whitted": whitted.render_whitted, "ao": ao.render_ao}[settings.integrator]
        result = integrate(scene, spp=settings.spp, time_budget=time_budget, seed=settings.seed,
                           progress=progress, aovs=aovs or denoise, first_sample=first_sample)
    image, buffers = result.image, result.aovs
    if denoise:
        image, buffers = _denoised(image, buffers, aovs)
    return RenderResult(image=image, aovs=buffers, encoding=settings.png_encoding, spp=result.spp,
                        interrupted=result.interrupted, seconds=time.perf_counter() - started,
                        settings=recorded_settings(scene))


def _denoised(image, buffers: dict, keep_terms: bool):
    """(denoised image, term buffers with the raw image added as ``"raw"``; the others only if ``keep_terms``)."""
    from .denoise import RAW, denoise_terms

    denoised = denoise_terms(image, buffers)
    return denoised, {**(buffers if keep_terms else {}), RAW: image}


def recorded_settings(scene: Scene) -> dict:
    """What an image file records of its render: the scene file, the size and every render setting."""
    from dataclasses import asdict

    return {"scene": scene.path.name if scene.path else None, "width": scene.camera.width,
            "height": scene.camera.height, **asdict(scene.settings)}
