"""One page's scene state, and everything it renders.

The state is the scene file's description (:func:`inei.api.scene_description`), edited by
the page's messages, plus which lights are switched off and what the image shows. Every
edit is validated by the scene file's own schema before it is kept, so the state is always
a scene file: the downloaded TOML is the description itself (less the lights switched
off), and ``inei render`` of it gives the very image the page shows.

A glTF file opens as a description that names it as its one object, with its lights and
camera as tables (:func:`gltf_description`); the classic materials of mesh files become
``[materials.NAME]`` tables that their objects' ``materials`` key names
(:func:`with_mesh_materials_as_tables`), so they are edited like the scene's own.

Rendering follows the description without rebuilding what did not change: the objects are
built when the scene is opened (meshes read once); lights, materials and render settings are rebuilt
from their tables on every change (they are small); the local model's visibility is kept
(:meth:`inei.integrators.local.LocalRenderer.for_scene`) until the camera or spp changes,
so a light or material change costs only the shading. The path, Whitted and ao views
refine one sample per pixel per pass while nothing changes, up to the scene's spp.

Nothing here knows about the web: :mod:`inei.web.app` hands messages in and sends the
replies out, and tests drive a session directly.
"""
from __future__ import annotations

import copy
import json
import logging
import tempfile
import time
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional, Union

import numpy as np
from pydantic import ValidationError

from .. import api
from ..errors import InputError
from ..integrators.local import LocalRenderer
from ..io.scene_file import SceneFolder, validation_error_line
from ..result import RenderResult
from ..scene import schema
from ..scene.build import Scene, build_camera, build_lights, build_material, build_scene, build_settings
from ..shading.matching import match_material
from . import frames, navigation
from .protocol import (AddLight, Bounds, CameraMove, Download, Explain, Message, MoveLight, Open, RemoveLight, Reset,
                       Set, SwitchLight, View, parse_message)

log = logging.getLogger("inei.web")

EDITABLE_TABLES = ("render", "camera", "lights", "materials")
"""The description's tables a page may change; ``objects`` (which name files) stay as the file has them."""
LOCKED_KEYS = ("path", "mesh")
"""Keys that name files: never set from a page."""
PER_LIGHT_VIEWS = ("light", "spot", "attenuation")
LOCAL_LIGHT_SPECS = {"directional": schema.DirectionalLightSpec, "point": schema.PointLightSpec,
                     "spot": schema.SpotLightSpec}
NEW_LIGHT_COLOUR = 0.5
NEW_SPOT_CUTOFF = 30.0
SPLIT_PATH_SPP = 256
"""Samples per pixel the path half of a local | path split refines to (the local spp is antialiasing)."""
GLTF_SUFFIXES = (".gltf", ".glb")
SCENE_SUFFIXES = (".toml",) + GLTF_SUFFIXES
MAX_LISTED_SCENES = 500
MAX_LISTED_DEPTH = 4
ARROW_FRACTION = 0.15
"""Drawn vectors are this fraction of the distance from the eye to the explained point."""
LOBE_SAMPLES = 181
SPLITS = {
    "none": (("", {}),),
    "specular": (("Phong", {"specular": "phong"}), ("Blinn-Phong", {"specular": "blinn"})),
    "convention": (("lecture", {"convention": "lecture"}), ("OpenGL", {"convention": "opengl"})),
    "integrator": (("local", {"integrator": "local"}), ("path", {"integrator": "path"})),
}
"""Each split view's (label, render-setting overrides) for its left and right halves."""

Reply = Union[dict, tuple]
"""A JSON reply (dict), or a binary one: (header dict, payload bytes)."""


MAX_NOTICE_CHARS = 400


class CachedFolder(SceneFolder):
    """The scene's folder, with environment maps read once (lights are rebuilt on every change)."""

    def __init__(self, folder, root):
        super().__init__(folder, root)
        self._maps: dict = {}

    def environment_map(self, path: str):
        if path not in self._maps:
            self._maps[path] = super().environment_map(path)
        return self._maps[path]


class OpeningFolder(CachedFolder):
    """The scene's folder while a scene opens: meshes read once though the scene is built twice."""

    def __init__(self, folder, root):
        super().__init__(folder, root)
        self._meshes: dict = {}

    def mesh(self, path: str):
        if path not in self._meshes:
            self._meshes[path] = super().mesh(path)
        return self._meshes[path]


def gltf_description(path: Path, root: Path) -> dict:
    """A glTF file as a scene description that the page edits like a scene file's.

    The file is the one object (its ``mesh``, with its own materials); the lights and the
    camera that :func:`inei.load_scene` gives it (its own, else a framing camera and a
    headlight) become ``[[lights]]`` and ``[camera]`` tables, and two-sided lighting is
    kept as it chooses.
    """
    from ..compose import light_description

    scene = api.load_scene(path, root=root)
    camera = scene.camera
    keys = {"position": _plain(camera.position), "look_at": _plain(camera.look_at), "up": _plain(camera.up),
            "fov": float(camera.fov), "resolution": [int(camera.width), int(camera.height)]}
    if camera.projection == "orthographic":
        keys.update(projection="orthographic", view_height=float(camera.view_height))
    description = {"title": scene.title, "camera": keys, "lights": [light_description(light) for light in scene.lights],
                   "objects": [{"mesh": path.name}]}
    if scene.settings.two_sided:
        description["render"] = {"two_sided": True}
    return description


def with_mesh_materials_as_tables(description: dict, base: Scene) -> tuple[dict, list[str]]:
    """The description with the mesh files' classic materials as ``[materials.NAME]`` tables, and those left as they are.

    Each object that keeps its mesh file's materials names them in its ``materials``
    (mesh material → scene material), so the page edits them like the scene's own and the
    downloaded scene renders the edits. A material with textures or a glTF metallic-roughness
    description has no scene-file table, nor has one of two that share a name: it stays the
    mesh's own ("FILE: NAME" in the list).
    """
    from ..compose import material_description

    tables = dict(description.get("materials", {}))
    scene_materials = {id(material) for material in base.materials.values()}
    objects, kept = [], []
    for table, built in zip(description.get("objects", []), base.objects):
        table = dict(table)
        objects.append(table)
        if "mesh" not in table or "material" in table:
            continue
        replacements = dict(table.get("materials", {}))
        own = [m for m in built.mesh.materials if id(m) not in scene_materials]
        names = [m.name for m in own]
        for material in own:
            if not material.name:   # a mesh without materials (PLY, STL): the default material, no name to replace
                continue
            if names.count(material.name) > 1 or not _has_table(material):
                kept.append(f"{table['mesh']}: {material.name}")
                continue
            name, suffix = material.name, 1
            while name in tables:
                name, suffix = f"{material.name}_{suffix}", suffix + 1
            tables[name] = material_description(material, name_of=None)
            replacements[material.name] = name
        if replacements:
            table["materials"] = replacements
    if not objects or tables == description.get("materials", {}):
        return description, kept
    return {**description, "materials": tables, "objects": objects}, kept


def _has_table(material) -> bool:
    """True for a material that a ``[materials.NAME]`` table says whole (no textures, no metallic-roughness, no back)."""
    from dataclasses import fields

    from ..materials.textures import TextureRef

    untextured = not any(isinstance(getattr(material.textures, item.name), TextureRef)
                         for item in fields(material.textures))
    return untextured and material.metallic_roughness is None and material.back is None


def _plain(vector) -> list:
    return [float(c) for c in vector]


@dataclass
class Progressive:
    """A progressive integrator's image refined pass by pass: the running sum of one-sample passes.

    Passes take disjoint sample ranges (``first_sample``), so after n passes the mean is the
    render with spp = n (:func:`inei.api.render`).
    """

    scene: Scene
    target: int
    terms: bool = False
    total: Optional[np.ndarray] = None
    term_totals: dict = field(default_factory=dict)
    samples: int = 0

    @property
    def done(self) -> bool:
        return self.samples >= self.target

    def advance(self) -> None:
        from ..integrators import ao, path, whitted

        integrate = {"path": path.render_path, "whitted": whitted.render_whitted, "ao": ao.render_ao}
        settings = self.scene.settings
        # One sample a pass: every pixel alike (adaptive sampling shares out a whole budget at once)
        scene = self.scene.with_settings(sampling="uniform") if settings.sampling != "uniform" else self.scene
        result = integrate[settings.integrator](scene, spp=1, seed=settings.seed, aovs=self.terms,
                                                first_sample=self.samples)
        image = result.image.astype(np.float64)
        self.total = image if self.total is None else self.total + image
        for name, buffer in result.aovs.items():
            self.term_totals[name] = self.term_totals.get(name, 0.0) + buffer.astype(np.float64)
        self.samples += 1

    def image(self, denoised: bool = False) -> np.ndarray:
        mean = (self.total / self.samples).astype(np.float32)
        if not denoised:
            return mean
        from ..denoise import denoise_terms

        return denoise_terms(mean, {name: (t / self.samples).astype(np.float32) for name, t in self.term_totals.items()})


def _rgb(value) -> list:
    return [float(c) for c in np.broadcast_to(np.asarray(value, float), (3,))]


def _error(error: InputError, folder: Path) -> dict:
    """An InputError as the page shows it: one line, files named relative to the served folder."""
    line = error.line().replace(str(folder) + "/", "")
    return {"type": "error", "message": line}


class ExplorerSession:
    """The scene state of one page, and its replies to that page's messages.

    Parameters
    ----------
    folder : path
        The served folder: every file read must resolve inside it.
    bounds : Bounds
    """

    def __init__(self, folder, bounds: Bounds = Bounds()):
        self.folder = Path(folder).resolve()
        self.bounds = bounds
        self.scene_path: Optional[Path] = None
        self.description: dict = {}
        self.off: set[int] = set()
        self.view = View(type="view")
        self.base: Optional[Scene] = None
        self.notices: list[str] = []
        self.last_seq = 0
        self.dirty = False
        self._names: dict[int, str] = {}
        self._spec: Optional[schema.SceneSpec] = None
        self._scene: Optional[Scene] = None
        self._renderer: Optional[LocalRenderer] = None
        self._renderer_key = None
        self._local: dict = {}
        self._progressive: dict = {}
        self._resources: Optional[CachedFolder] = None

    # --- messages in, replies out ---------------------------------------------------------

    def step(self, batch: list) -> list[Reply]:
        """Apply the messages that arrived since the last step, then render one frame if anything changed.

        Messages that arrive while a frame renders wait for the next step, so however fast
        the page sends them, only the newest state is rendered: stale frames are never made.
        """
        replies: list[Reply] = []
        messages = []
        for data in batch:
            try:
                messages.append(parse_message(data, self.bounds))
            except InputError as error:
                replies.append(_error(error, self.folder))
        for message in _superseded_dropped(messages):
            try:
                self.last_seq = max(self.last_seq, message.seq)
                replies.extend(self.apply(message))
            except InputError as error:
                replies.append(_error(error, self.folder))
            except Exception as error:   # a bug: reported to this page, the server goes on
                log.exception("inei serve: a message failed")
                replies.append({"type": "error", "message": f"internal error: {type(error).__name__}: {error}"})
        if self.base is not None and (self.dirty or self.refining):
            try:
                replies.append(self.frame())
            except InputError as error:
                replies.append(_error(error, self.folder))
                self._stop()
            except Exception as error:
                log.exception("inei serve: a frame failed")
                replies.append({"type": "error", "message": f"internal error: {type(error).__name__}: {error}"})
                self._stop()
        # The newest state only, after the frame: the page paints first and updates its controls after.
        states = [r for r in replies if isinstance(r, dict) and r["type"] == "state"]
        return [r for r in replies if not (isinstance(r, dict) and r["type"] == "state")] + states[-1:]

    def _stop(self) -> None:
        self.dirty = False
        for progressive in self._progressive.values():
            progressive.target = progressive.samples

    def apply(self, message: Message) -> list[Reply]:
        if isinstance(message, Open):
            self.open(message.scene, message.entry)
            return [self.state()]
        if self.base is None:
            raise InputError(None, message.type, "open a scene first")
        if isinstance(message, Set):
            structural = self.set(message.path, message.value)
            return [self.state()] if structural else []
        if isinstance(message, AddLight):
            self.add_light(message.kind)
        elif isinstance(message, RemoveLight):
            self._light_index(message.index)
            self._edit(lambda d: d["lights"].pop(message.index))
            self.off = {i if i < message.index else i - 1 for i in self.off if i != message.index}
            self._changed()   # the lights as rendered, with the switched-off ones renumbered
        elif isinstance(message, SwitchLight):
            self._light_index(message.index)
            self.off = (self.off | {message.index}) if not message.on else (self.off - {message.index})
            self._changed()
        elif isinstance(message, View):
            if message.mode in PER_LIGHT_VIEWS and message.light >= len(self.scene().lights):
                raise InputError(None, "view.light", f"lights switched on: {len(self.scene().lights)}")
            self.view = message
            self._changed(keep_results=True)
            return []
        elif isinstance(message, CameraMove):
            keys = navigation.CAMERA_MOVES[message.op](self.scene().camera, message.dx, message.dy)
            self._edit(lambda d: d.setdefault("camera", {}).update(keys))
        elif isinstance(message, MoveLight):
            self.move_light(message.index, message.x, message.y)
        elif isinstance(message, Explain):
            return [self.explain(message.x, message.y)]
        elif isinstance(message, Download):
            return [self.download(message.format)]
        elif isinstance(message, Reset):
            self.open(str(self.scene_path.relative_to(self.folder)))
        return [self.state()]

    # --- the scene state ------------------------------------------------------------------

    def open(self, relative: str, entry: Optional[str] = None) -> None:
        """Open a scene file of the served folder (``relative`` to it), or a gallery entry's image of it."""
        path = self.folder / relative
        if path.suffix.lower() not in SCENE_SUFFIXES:
            raise InputError(relative, "scene", "the explorer opens TOML scene files and glTF files")
        if path.suffix.lower() in GLTF_SUFFIXES:
            description = gltf_description(path, self.folder)
        else:
            description = api.scene_description(path, root=self.folder)
        if entry is not None:
            overrides = gallery_overrides(self.folder).get((relative, entry))
            if overrides is None:
                raise InputError(relative, "entry", "no such gallery entry for this scene")
            description["render"] = {**description.get("render", {}), **overrides}
        spec = self._checked(description, path)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            resources = OpeningFolder(path.parent, self.folder)
            base = build_scene(spec, resources, path)
            editable, kept = with_mesh_materials_as_tables(description, base)
            if editable != description:   # built again with the mesh materials as scene materials (meshes read once)
                description, spec = editable, self._checked(editable, path)
                base = build_scene(spec, resources, path)
            from ..integrators.checks import warn_scene_problems

            warn_scene_problems(base)
        self.scene_path, self.description, self.base, self.off = path.resolve(), description, base, set()
        self.notices = list(dict.fromkeys(str(w.message).replace(str(self.folder) + "/", "") for w in caught))
        if kept:
            self.notices.append(f"not editable here (textured or glTF metallic-roughness materials have no scene-file "
                                f"table; they render as their files have them): {', '.join(kept)}"[:MAX_NOTICE_CHARS])
        self._names = {id(material): name for name, material in base.materials.items()}
        self._resources = CachedFolder(path.parent, self.folder)
        self._renderer, self._renderer_key = None, None
        self.view = View(type="view")
        self._changed(spec)

    def rendered_description(self, description: Optional[dict] = None) -> dict:
        """The description as rendered: the lights switched off left out."""
        description = self.description if description is None else description
        lights = [light for i, light in enumerate(description.get("lights", [])) if i not in self.off]
        rendered = {key: value for key, value in description.items() if key != "lights"}
        return {**rendered, "lights": lights} if lights else rendered

    def _checked(self, description: dict, path=None) -> schema.SceneSpec:
        """The description validated by the scene file's schema and within the explorer's bounds."""
        path = path if path is not None else self.scene_path
        try:
            spec = schema.SceneSpec.model_validate(description)
        except ValidationError as error:
            raise validation_error_line(path, error) from None
        bounds = self.bounds
        width, height = spec.camera.resolution
        if max(width, height) > bounds.max_resolution:
            raise InputError(path, "camera.resolution",
                             f"the explorer renders at most {bounds.max_resolution} pixels a side (got {width}x{height})")
        most = bounds.max_local_spp if spec.render.integrator == "local" else bounds.max_progressive_spp
        if spec.render.spp > most:
            raise InputError(path, "render.spp",
                             f"the explorer's {spec.render.integrator} view takes at most {most} spp (got {spec.render.spp})")
        if len(spec.lights) > bounds.max_lights:
            raise InputError(path, "lights", f"the explorer takes at most {bounds.max_lights} lights")
        return spec

    def _edit(self, change) -> None:
        """Apply ``change`` to a copy of the description and keep it only if the result is a valid scene."""
        candidate = copy.deepcopy(self.description)
        change(candidate)
        self._checked(candidate)
        spec = self._checked(self.rendered_description(candidate))
        self.description = candidate
        self._changed(spec)

    def _changed(self, spec: Optional[schema.SceneSpec] = None, keep_results: bool = False) -> None:
        """Mark the view for a new frame; unless ``keep_results``, the description changed (``spec``: as rendered)."""
        if not keep_results:
            self._spec = spec if spec is not None else self._checked(self.rendered_description())
            self._scene, self._local, self._progressive = None, {}, {}
            local_lights = sum(light.type in LOCAL_LIGHT_SPECS for light in self._spec.lights)
            if self.view.mode in PER_LIGHT_VIEWS and self.view.light >= local_lights:   # its light went
                self.view = self.view.model_copy(update={"mode": "beauty", "light": 0})
        self.dirty = True

    def _light_index(self, index: int) -> dict:
        lights = self.description.get("lights", [])
        if index >= len(lights):
            raise InputError(None, "index", f"there are {len(lights)} lights")
        return lights[index]

    def set(self, path: list, value) -> bool:
        """Set (``None``: remove) one key of an editable table; True when the controls must be rebuilt."""
        table, *rest = path
        if table not in EDITABLE_TABLES:
            raise InputError(None, "path", f"only {', '.join(EDITABLE_TABLES)} can be changed")
        if any(isinstance(key, str) and key in LOCKED_KEYS for key in rest):
            raise InputError(None, "path", "keys that name files cannot be changed here")
        if table in ("render", "camera"):
            if len(rest) != 1 or not isinstance(rest[0], str):
                raise InputError(None, "path", f"[{table!r}, KEY]")
            key = rest[0]
            self._edit(lambda d: _assign(d.setdefault(table, {}), key, value))
            return False
        if len(rest) != 2 or not isinstance(rest[1], str):
            raise InputError(None, "path", f"[{table!r}, {'INDEX' if table == 'lights' else 'NAME'}, KEY]")
        owner, key = rest
        if table == "lights":
            if not isinstance(owner, int):
                raise InputError(None, "path", "a light is named by its index")
            self._light_index(owner)
            if key == "type":
                if value not in LOCAL_LIGHT_SPECS:
                    raise InputError(None, "type", f"one of {', '.join(LOCAL_LIGHT_SPECS)}")
                fields = LOCAL_LIGHT_SPECS[value].model_fields
                self._edit(lambda d: d["lights"].__setitem__(
                    owner, {k: v for k, v in {**d["lights"][owner], "type": value}.items() if k in fields}))
                return True
            self._edit(lambda d: _assign(d["lights"][owner], key, value))
            return False
        if owner not in self.description.get("materials", {}):
            raise InputError(None, "path", f"no material {str(owner)[:40]!r}")
        self._edit(lambda d: _assign(d["materials"][owner], key, value))
        return False

    def add_light(self, kind: str) -> None:
        camera = self.scene().camera
        right, up, backward = camera.basis()
        target = np.asarray(camera.look_at)
        distance = float(np.linalg.norm(np.asarray(camera.position) - target))
        position = target + distance * 0.5 * (right + up + backward)
        colours = {"diffuse": [NEW_LIGHT_COLOUR] * 3, "specular": [NEW_LIGHT_COLOUR] * 3}
        light = {"type": kind, **colours}
        if kind == "directional":
            light["direction"] = [float(c) for c in target - position]
        else:
            light["position"] = [float(c) for c in position]
        if kind == "spot":
            light.update(direction=[float(c) for c in target - position], spot_cutoff=NEW_SPOT_CUTOFF)
        self._edit(lambda d: d.setdefault("lights", []).append(light))

    def move_light(self, index: int, x: float, y: float) -> None:
        light = self._light_index(index)
        if light.get("type") not in ("point", "spot"):
            raise InputError(None, f"lights[{index}]", "only point and spot lights have a position to drag")
        current = schema.SceneSpec.model_validate(self.description).lights[index].position
        position = navigation.under_pixel(self.scene().camera, x, y, current)
        self._edit(lambda d: d["lights"][index].__setitem__("position", position))

    # --- building what the description says ----------------------------------------------

    def scene(self) -> Scene:
        """The scene as rendered now (lights, materials, settings and camera from the description)."""
        if self._scene is None:
            spec, base, file = self._spec, self.base, str(self.scene_path)
            materials = {name: build_material(name, m, spec.materials, file) for name, m in spec.materials.items()}
            lights, emitters = build_lights(spec.lights, self._resources, file)
            objects = [replace(o, mesh=replace(o.mesh, materials=[self._current(m, materials) for m in o.mesh.materials]))
                       for o in base.objects]
            self._scene = replace(base, camera=build_camera(spec.camera, file), settings=build_settings(spec.render),
                                  lights=lights, emitters=emitters, objects=objects, materials=materials)
        return self._scene

    def _current(self, material, materials: dict):
        """A material of the file's objects as the description has it now (a mesh's own materials as they are)."""
        name = self._names.get(id(material))
        return materials[name] if name is not None else material

    def renderer(self, scene: Scene) -> LocalRenderer:
        """The local model's renderer for ``scene``: visibility kept while the camera and spp stay."""
        key = (scene.camera, scene.settings.spp)
        if self._renderer_key != key:
            self._renderer = None   # let the old visibility go before the new one is made
            self._renderer = LocalRenderer(replace(self.base, camera=scene.camera, settings=scene.settings))
            self._renderer_key = key
        renderer = self._renderer
        settings = scene.settings
        materials = [match_material(self._current(m, scene.materials), settings.specular, settings.blinn_match)
                     for m in renderer.geometry.materials]
        return renderer.for_scene(scene, materials)

    def variants(self) -> tuple:
        """(label, scene) of each half of the view (one when it is not split)."""
        scene = self.scene()
        return tuple((label, scene.with_settings(**overrides) if overrides else scene)
                     for label, overrides in SPLITS[self.view.split])

    @property
    def refining(self) -> bool:
        return any(not p.done for p in self._progressive.values())

    def _progressive_for(self, key, scene: Scene) -> Progressive:
        if key not in self._progressive:
            target = scene.settings.spp if self.view.split != "integrator" else max(scene.settings.spp, SPLIT_PATH_SPP)
            self._progressive[key] = Progressive(scene, min(target, self.bounds.max_progressive_spp),
                                                 terms=self.view.denoise and scene.settings.integrator == "path")
        return self._progressive[key]

    # --- frames -------------------------------------------------------------------------

    def _side(self, key, scene: Scene) -> tuple[np.ndarray, dict]:
        """One half of the view: its (H, W, 3) uint8 pixels and what the page says about it."""
        settings = scene.settings
        if settings.integrator != "local":
            progressive = self._progressive_for((key, self.view.denoise), scene)
            if not progressive.done:
                progressive.advance()
            image = progressive.image(denoised=progressive.terms)
            return frames.colour_view(image, settings.png_encoding), {"samples": progressive.samples,
                                                                      "target": progressive.target}
        mode = self.view.mode
        terms = mode != "beauty"
        cache_key = (key, terms)
        if cache_key not in self._local:
            self._local[cache_key] = self.renderer(scene).render(aovs=terms)
        result = self._local[cache_key]
        if not terms:
            return frames.colour_view(result.image, settings.png_encoding), {}
        return term_view(result.aovs, mode, self.view.light, len(scene.lights), settings.png_encoding)

    def frame(self) -> tuple:
        """The view as a binary reply: its header and its RGB pixels (3 bytes a pixel, row by row)."""
        started = time.perf_counter()
        sides = [(label, *self._side(label, scene)) for label, scene in self.variants()]
        pixels = sides[0][1] if len(sides) == 1 else frames.split(sides[0][1], sides[1][1])
        self.dirty = False
        scene = self.scene()
        header = {"type": "frame", "seq": self.last_seq, "width": int(pixels.shape[1]), "height": int(pixels.shape[0]),
                  "sides": [{"label": label, **info} for label, _, info in sides],
                  "lights": self.light_handles(scene), "render_ms": round(1000 * (time.perf_counter() - started), 2)}
        return header, np.ascontiguousarray(pixels).tobytes()

    def light_handles(self, scene: Scene) -> list:
        """Where the point and spot lights are in the image, for dragging them."""
        handles = []
        for index, light in enumerate(self._spec_full().lights):
            position = getattr(light, "position", None)
            if light.type not in ("point", "spot") or position is None:
                continue
            x, y, depth = scene.camera.project(np.asarray(position, float))
            if depth > 0 and np.isfinite(x) and np.isfinite(y):
                handles.append({"index": index, "x": float(x), "y": float(y), "on": index not in self.off})
        return handles

    def _spec_full(self) -> schema.SceneSpec:
        return schema.SceneSpec.model_validate(self.description)

    # --- the page's other requests ------------------------------------------------------

    def state(self) -> dict:
        """The description, its values with every default filled in, and what the page lists."""
        spec = self._spec_full()
        lights = spec.lights
        on = [i for i in range(len(lights)) if i not in self.off]
        return {"type": "state", "scene": str(self.scene_path.relative_to(self.folder)),
                "title": self.base.title, "description": self.description,
                "values": {"render": spec.render.model_dump(), "camera": spec.camera.model_dump(),
                           "lights": [light.model_dump() for light in lights],
                           "materials": {name: m.model_dump() for name, m in spec.materials.items()}},
                "off": sorted(self.off), "rendered_lights": [i for i in on if lights[i].type in LOCAL_LIGHT_SPECS],
                "view": self.view.model_dump(exclude={"seq", "type"}), "notices": self.notices,
                "bounds": self.bounds.__dict__}

    def explain(self, x: int, y: int) -> dict:
        """The equation at pixel (x, y): the text of :func:`inei.explain.explain`, and for the local model
        the vectors to draw and the lobes to plot."""
        from ..explain import explain, explain_pixel

        scene = self.scene()
        if not (x < scene.camera.width and y < scene.camera.height):
            raise InputError(None, "explain", f"pixel ({x}, {y}) lies outside the {scene.camera.width}x"
                                              f"{scene.camera.height} image")
        if scene.settings.integrator != "local":
            return {"type": "explain", "x": x, "y": y, "text": explain(scene, x, y).text()}
        explanation = explain_pixel(scene, x, y, self.renderer(scene))
        reply = {"type": "explain", "x": x, "y": y, "text": explanation.text(),
                 "total": [float(c) for c in explanation.total], "rendered": [float(c) for c in explanation.rendered],
                 "shown": [int(c) for c in frames.colour_view(explanation.total[None, None], scene.settings.png_encoding)[0, 0]],
                 "lights": [], "lobes": []}
        if explanation.evaluations:
            reply.update(pixel_vectors(scene, explanation))
        return reply

    def download(self, kind: str) -> tuple:
        """The scene as TOML, or the image of the whole view (no split, no term view) as PNG or EXR."""
        stem = self.scene_path.stem + "-explored"
        if kind == "toml":
            import tomli_w

            text = tomli_w.dumps(self.rendered_description())
            return {"type": "file", "name": f"{stem}.toml", "mime": "application/toml"}, text.encode("utf-8")
        scene = self.scene()
        settings = scene.settings
        if settings.integrator == "local":
            renderer = self.renderer(scene)
            rendered = renderer.render(aovs=kind == "exr")
            image, terms, spp = rendered.image, rendered.aovs, settings.spp
        else:
            progressive = self._progressive_for(("", self.view.denoise), scene)
            if progressive.samples == 0:
                progressive.advance()
            image, terms, spp = progressive.image(denoised=progressive.terms), {}, progressive.samples
        result = RenderResult(image=image, aovs=terms, encoding=settings.png_encoding, spp=spp,
                              settings=api.recorded_settings(scene))
        with tempfile.TemporaryDirectory(prefix="inei-serve-") as folder:
            path = Path(folder) / f"{stem}.{kind}"
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result.save(path)
            data = path.read_bytes()
        mime = "image/png" if kind == "png" else "image/x-exr"
        return {"type": "file", "name": path.name, "mime": mime}, data


def _superseded_dropped(messages: list) -> list:
    """The messages less each ``set`` that the next message sets again (a slider's stale positions)."""
    kept = []
    for message, following in zip(messages, messages[1:] + [None]):
        if isinstance(message, Set) and isinstance(following, Set) and following.path == message.path:
            continue
        kept.append(message)
    return kept


def _assign(table: dict, key: str, value) -> None:
    if value is None:
        table.pop(key, None)
    else:
        table[key] = value


def term_view(aovs: dict, mode: str, light: int, light_count: int, encoding: str) -> tuple[np.ndarray, dict]:
    """A term view of the local model's term buffers: (pixels, what the page says about it).

    ``ambient`` is L_glob ⊗ K_amb + Σ_k C_spot^k I_amb^k; ``diffuse`` and ``specular`` are
    Σ_k of the light's term as it enters the sum; ``light`` is one light's three terms;
    ``emission`` is L_emi + L_glob ⊗ K_amb; ``spot`` and ``attenuation`` are C_spot and d of
    one light as heat maps.
    """
    def total(names):
        return sum((aovs[name].astype(np.float64) for name in names), np.zeros_like(aovs["emission"], np.float64))

    lights = range(light_count)
    if mode in ("spot", "attenuation"):
        pixels, bar = frames.heat_view(aovs[f"light{light}.{mode}"])
        return pixels, {"colorbar": bar, "term": f"light {light}: {'C_spot' if mode == 'spot' else 'd'}"}
    names = {"ambient": ["global_ambient"] + [f"light{k}.ambient" for k in lights],
             "diffuse": [f"light{k}.diffuse" for k in lights],
             "specular": [f"light{k}.specular" for k in lights],
             "light": [f"light{light}.{term}" for term in ("ambient", "diffuse", "specular")],
             "emission": ["emission", "global_ambient"]}[mode]
    return frames.colour_view(total(names), encoding), {"term": " + ".join(names)}


def pixel_vectors(scene: Scene, explanation) -> dict:
    """N, V and each light's L, R, H at the pixel's first evaluation, as arrows in the image, and the lobes.

    Each arrow is (x0, y0, x1, y1) in pixels: from the point to the point plus the vector
    times :data:`ARROW_FRACTION` of the point's distance from the eye. The lobes are
    :mod:`inei.shading.lobes`' Phong and Blinn-Phong lobes at the light's angle of incidence.
    """
    from ..shading.lobes import blinn_lobe, phong_lobe

    evaluation = max(explanation.evaluations, key=lambda e: e.weight)
    terms, point = evaluation.terms, np.asarray(evaluation.point, float)
    camera = scene.camera
    length = ARROW_FRACTION * (camera.view_height if camera.orthographic
                               else float(np.linalg.norm(point - np.asarray(camera.position))))
    start = camera.project(point)

    def arrow(vector) -> list:
        end = camera.project(point + length * np.asarray(vector, float))
        return [float(start[0]), float(start[1]), float(end[0]), float(end[1])]

    shininess = float(evaluation.material.shininess) if evaluation.material is not None else 0.0
    normal, to_eye = terms.normal[0], terms.to_eye[0]
    lights, lobes = [], []
    for k, light in enumerate(terms.lights):
        to_light = light.to_light[0]
        lights.append({"name": explanation.light_names[k], "L": arrow(to_light), "R": arrow(light.reflected[0]),
                       "H": arrow(light.half[0])})
        incidence = float(np.degrees(np.arccos(np.clip(np.dot(normal, to_light), -1.0, 1.0))))
        if incidence <= 90.0:
            phong, blinn = phong_lobe(incidence, shininess, LOBE_SAMPLES), blinn_lobe(incidence, shininess, LOBE_SAMPLES)
            lobes.append({"incidence": incidence, "shininess": shininess, "angles": phong.angles.tolist(),
                          "phong": phong.radii.tolist(), "blinn": blinn.radii.tolist()})
        else:
            lobes.append(None)
    return {"N": arrow(normal), "V": arrow(to_eye), "lights": lights, "lobes": lobes}


def list_scenes(folder) -> list[str]:
    """The scene files (TOML, glTF) of the served folder and its subfolders (relative paths, sorted; bounded)."""
    folder = Path(folder).resolve()
    found = []
    for path in sorted(folder.rglob("*")):
        if len(found) >= MAX_LISTED_SCENES:
            break
        relative = path.relative_to(folder)
        if len(relative.parts) > MAX_LISTED_DEPTH or path.suffix.lower() not in SCENE_SUFFIXES:
            continue
        try:
            inside = path.resolve().is_relative_to(folder) and path.is_file()
        except OSError:
            continue
        if inside and not (path.suffix.lower() == ".toml" and _other_toml(path)):
            found.append(relative.as_posix())
    return found


LISTED_PARSE_MAX_BYTES = 2**20
"""Files up to this size are parsed when listed, to leave out TOML files that are not scenes (batch jobs)."""


def _other_toml(path: Path) -> bool:
    """True for a TOML file whose top-level keys are not a scene's (one that does not parse is listed: opening it says why)."""
    import tomllib

    try:
        if path.stat().st_size > LISTED_PARSE_MAX_BYTES:
            return False
        keys = set(tomllib.loads(path.read_text(encoding="utf-8")))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return False
    return not keys <= set(schema.SceneSpec.model_fields)


def gallery_overrides(folder) -> dict:
    """{(scene, "entry: label"): render overrides} of the lecture gallery's images whose scene is in ``folder``."""
    from ..gallery import ENTRIES, SceneImage

    folder = Path(folder)
    settings = set(schema.RenderSpec.model_fields)
    found = {}
    for entry in ENTRIES:
        for image in entry.images:
            if isinstance(image, SceneImage) and (folder / image.scene).is_file():
                found[(image.scene, f"{entry.title}: {image.label}")] = {k: v for k, v in image.overrides if k in settings}
    return found


def scene_list(folder) -> dict:
    """The ``scenes`` reply: the served folder's scene files and gallery entries."""
    entries = [{"scene": scene, "entry": entry} for (scene, entry) in gallery_overrides(folder)]
    return {"type": "scenes", "scenes": list_scenes(folder), "gallery": entries}


def dumps(reply: dict) -> str:
    return json.dumps(reply, allow_nan=False)
