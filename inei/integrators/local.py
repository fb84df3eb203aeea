"""The local illumination model over an image: visibility, G-buffer, shading, antialiasing.

For every sample of every pixel the nearest triangle is found (once: the G-buffer is
cached, so re-shading after editing lights or materials costs only the shading), then the
lecture's equation is evaluated by the fused kernels of :mod:`inei.shading.kernels`.

Shading modes (``settings.shading``):

``"phong"``
    per sample, with the interpolated vertex normal (Phong shading);
``"gouraud"``
    per triangle corner, with the vertex normal, then colours interpolated;
``"flat"``
    once per triangle, at its centroid with its geometric normal.

Term buffers (AOVs), each the pixel average over its samples:
``emission``, ``global_ambient``, ``background`` (the background's share of the pixel),
and per light k ``light{k}.ambient``, ``light{k}.diffuse``, ``light{k}.specular`` (as they
enter the sum, i.e. already multiplied by C_spot and d), ``light{k}.spot`` (C_spot) and
``light{k}.attenuation`` (d); plus ``normal``, ``depth`` (distance along the view axis,
inf where nothing is hit) and ``position``. The colour buffers add up to the unclamped
beauty image.

Textures (:mod:`.texturing`) modulate the material parameters at the evaluation points
before the kernels run, and alpha-tested samples see through to the surface behind.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import cached_property
from typing import Callable, Optional

import numpy as np
from numba import njit

from ..budget import require
from ..camera import stratified_offsets
from ..geometry.merge import MergedGeometry, merge_objects
from ..geometry import visibility
from ..shading import kernels
from ..workers import run_workers, share
from . import texturing
from .result import IntegratorResult

SHADING_MODES = ("phong", "gouraud", "flat")
LOCAL_BYTES_PER_SAMPLE = 256
"""Estimated bytes per sample of the local model: its hit record, G-buffer entries (point, normal,
material, side), shaded colour and the slot that resolves it into its pixel."""


@dataclass
class Visibility:
    """The nearest hit of every sample of an (S, H, W) grid, and its covered samples.

    ``sample_index`` are the flat indices of the covered samples; ``face_ids``,
    ``barycentric`` (w, u, v) and ``hit_points`` have one row per covered sample.
    """

    shape: tuple[int, int, int]
    hits: visibility.Hits
    sample_index: np.ndarray
    hit_points: np.ndarray

    @property
    def covered_count(self) -> int:
        return len(self.sample_index)

    @cached_property
    def slots(self) -> np.ndarray:
        """(S·H·W,) int64: each sample's row among the covered samples, −1 if uncovered."""
        slot = np.full(int(np.prod(self.shape)), -1, np.int64)
        run_workers(_sample_slots, len(self.sample_index), self.sample_index, slot)
        return slot

    @cached_property
    def uncovered(self) -> np.ndarray:
        """Flat indices of the samples that hit nothing."""
        return np.flatnonzero(self.hits.face_id.reshape(-1) < 0)

    @cached_property
    def face_ids(self) -> np.ndarray:
        return self.hits.face_id.reshape(-1)[self.sample_index]

    @cached_property
    def barycentric(self) -> np.ndarray:
        u = self.hits.u.reshape(-1)[self.sample_index].astype(np.float64)
        v = self.hits.v.reshape(-1)[self.sample_index].astype(np.float64)
        return np.stack([1.0 - u - v, u, v], axis=1)


def primary_visibility(geometry: MergedGeometry, camera, spp: int,
                       textures: Optional[texturing.MaterialTextureTable] = None) -> Visibility:
    """Primary visibility for ``spp`` stratified samples per pixel (alpha-tested with ``textures``)."""
    offsets = stratified_offsets(spp)
    hits = visibility.primary_hits(geometry.positions, geometry.faces, camera, offsets)
    samples = _visibility(hits, geometry)
    if textures is not None:
        samples = texturing.alpha_tested(samples, geometry, textures, camera, offsets,
                                         lambda updated: _visibility(updated, geometry))
    return samples


def _visibility(hits: visibility.Hits, geometry: MergedGeometry) -> Visibility:
    sample_index = hits.covered()
    points = visibility.hit_points(hits, geometry.positions, geometry.faces, sample_index)
    return Visibility(hits.shape, hits, sample_index, points)


def shading_inputs(geometry: MergedGeometry, samples: Visibility, mode: str, eye,
                   two_sided: bool = True, to_eye=None) -> kernels.GBuffer:
    """The evaluations a shading mode needs: per sample (phong, flat) or per corner (gouraud).

    Which side is seen only matters under two-sided lighting; without it ``back_facing``
    is left all False (the kernels then never look at it). ``to_eye``, the one direction
    toward an orthographic camera, replaces ``eye`` for finding back faces.
    """
    if to_eye is not None:
        back_faces = np.einsum("fc,c->f", geometry.face_normals, np.asarray(to_eye, float)) < 0
        if mode == "phong":
            back_faces = back_faces[samples.face_ids] if two_sided else np.zeros(samples.covered_count, np.bool_)
            normals = visibility.interpolate_normals(samples.hits, geometry.normals, geometry.faces,
                                                     samples.sample_index)
            material_ids = (np.zeros(len(samples.sample_index), np.int32) if len(geometry.materials) == 1
                            else geometry.face_materials[samples.face_ids])
            return kernels.GBuffer(samples.hit_points, normals, material_ids, back_faces)
        if mode == "flat":
            centroids = geometry.positions[geometry.faces].mean(axis=1)
            return kernels.GBuffer(centroids, geometry.face_normals, geometry.face_materials, back_faces)
        return kernels.GBuffer(geometry.positions[geometry.faces].reshape(-1, 3),
                               geometry.normals[geometry.faces].reshape(-1, 3),
                               np.repeat(geometry.face_materials, 3), np.repeat(back_faces, 3))
    if mode == "phong":
        hits, index = samples.hits, samples.sample_index
        normals = visibility.interpolate_normals(hits, geometry.normals, geometry.faces, index)
        if two_sided:
            back = visibility.back_facing(hits, geometry.positions, geometry.faces, samples.hit_points, eye, index)
        else:
            back = np.zeros(len(index), np.bool_)
        if len(geometry.materials) == 1:
            material_ids = np.zeros(len(index), np.int32)
        else:
            material_ids = geometry.face_materials[samples.face_ids]
        return kernels.GBuffer(samples.hit_points, normals, material_ids, back)
    if mode == "flat":
        centroids = geometry.positions[geometry.faces].mean(axis=1)
        to_eye = np.asarray(eye) - centroids
        back = np.einsum("fc,fc->f", geometry.face_normals, to_eye) < 0
        return kernels.GBuffer(centroids, geometry.face_normals, geometry.face_materials, back)
    if mode == "gouraud":
        corner_points = geometry.positions[geometry.faces].reshape(-1, 3)
        corner_normals = geometry.normals[geometry.faces].reshape(-1, 3)
        centroids = geometry.positions[geometry.faces].mean(axis=1)
        back = np.einsum("fc,fc->f", geometry.face_normals, np.asarray(eye) - centroids) < 0
        return kernels.GBuffer(corner_points, corner_normals, np.repeat(geometry.face_materials, 3),
                             np.repeat(back, 3))
    raise ValueError(f"shading must be one of {SHADING_MODES}, got {mode!r}")


def gather(values: np.ndarray, geometry: MergedGeometry, samples: Visibility, mode: str) -> np.ndarray:
    """Per-evaluation values -> per covered sample (interpolating corners for Gouraud)."""
    if mode == "phong":
        return values
    if mode == "flat":
        return values[samples.face_ids]
    corners = values.reshape((geometry.triangle_count, 3) + values.shape[1:])[samples.face_ids]
    if values.ndim == 1:
        return np.einsum("mk,mk->m", samples.barycentric, corners).astype(np.float32)
    return np.einsum("mk,mkc->mc", samples.barycentric, corners).astype(np.float32)


# The helpers' workers run on threads (inei.workers), each on its contiguous share.
WORKER_OPTIONS = dict(cache=True, nogil=True, no_cfunc_wrapper=True)   # called from Python only


@njit(**WORKER_OPTIONS)
def _sample_slots(worker, worker_count, sample_index, slot):
    """slot[n] = m for the covered sample n = sample_index[m] (slot starts at −1)."""
    start, stop = share(worker, worker_count, sample_index.shape[0])
    for m in range(start, stop):
        slot[sample_index[m]] = m


@njit(**WORKER_OPTIONS)
def _resolve_kernel(worker, worker_count, slot, values, sample_count, fill, out):
    """out[p] = (Σ covered samples' values + uncovered count × fill) / S, per pixel p."""
    pixel_count = out.shape[0]
    start, stop = share(worker, worker_count, pixel_count)
    for p in range(start, stop):
        for c in range(values.shape[1]):
            total = 0.0
            for s in range(sample_count):
                m = slot[s * pixel_count + p]
                total += values[m, c] if m >= 0 else fill[c]
            out[p, c] = total / sample_count


@njit(**WORKER_OPTIONS)
def _scatter_kernel(worker, worker_count, sample_index, uncovered, values, fill, out):
    """One sample per pixel: out[sample_index[m]] = values[m], out[uncovered] = fill."""
    start, stop = share(worker, worker_count, sample_index.shape[0])
    for m in range(start, stop):
        for c in range(values.shape[1]):
            out[sample_index[m], c] = values[m, c]
    start, stop = share(worker, worker_count, uncovered.shape[0])
    for k in range(start, stop):
        for c in range(values.shape[1]):
            out[uncovered[k], c] = fill[c]


def resolve(values: np.ndarray, samples: Visibility, fill) -> np.ndarray:
    """Average covered-sample values into pixels; uncovered samples count as ``fill``."""
    sample_count, height, width = samples.shape
    channels = values.shape[1:]
    flat = np.ascontiguousarray(values, np.float32).reshape(len(values), int(np.prod(channels, dtype=np.int64)))
    fill = np.broadcast_to(np.asarray(fill, np.float32), (flat.shape[1],)).copy()
    out = np.empty((height * width, flat.shape[1]), np.float32)
    if sample_count == 1:
        run_workers(_scatter_kernel, len(out), samples.sample_index, samples.uncovered, flat, fill, out)
    else:
        run_workers(_resolve_kernel, len(out), samples.slots, flat, sample_count, fill, out)
    return out.reshape((height, width) + channels)


def shading_settings(camera, settings) -> kernels.ShadingSettings:
    """The shading kernels' settings of a render's settings, seen by ``camera``."""
    return kernels.ShadingSettings(
        # An orthographic camera has one viewing direction: V is constant.
        specular=settings.specular, convention=settings.convention,
        local_viewer=settings.local_viewer and not camera.orthographic,
        viewer_direction=tuple(camera.basis()[2]), global_ambient=settings.global_ambient,
        two_sided=settings.two_sided, clamp=settings.clamp, separate_specular=settings.separate_specular)


def compile_shading_aside(scene) -> None:
    """On an empty cache, compile ``scene``'s shading kernel on another core (:mod:`inei.compile_aside`)
    while this process compiles the visibility's: a first render takes about half the time."""
    materials = [material for o in scene.objects for material in o.mesh.materials][:1]  # one row has the types
    kernels.compile_shading_aside(kernels.light_table(scene.lights), kernels.material_table(materials),
                                  shading_settings(scene.camera, scene.settings))


class LocalRenderer:
    """Renders a scene with the local model, caching visibility for fast re-shading.

    >>> renderer = LocalRenderer(scene)                  # doctest: +SKIP
    >>> first = renderer.render()
    >>> warmer = renderer.render(lights=[...])           # only the shading runs again
    """

    def __init__(self, scene):
        self.scene = scene
        camera, spp = scene.camera, scene.settings.spp
        require(camera.width * camera.height * spp * LOCAL_BYTES_PER_SAMPLE,
                f"{spp} samples per pixel of a {camera.width} x {camera.height} image", scene.path, "render.spp")
        self.geometry = merge_objects(scene.objects)
        compile_shading_aside(scene)   # while the visibility compiles here (nothing when already compiled)
        self.textures = texturing.pack_material_textures(self.geometry.materials)
        if self.textures is not None:
            texturing.ensure_uvs(self.geometry)
        self.visibility = primary_visibility(self.geometry, scene.camera, scene.settings.spp, self.textures)
        self._inputs: dict[tuple, kernels.GBuffer] = {}
        self._surfaces: dict = {}

    def inputs(self, mode: str, two_sided: bool = True) -> kernels.GBuffer:
        """The cached shading inputs of a mode (back faces found only when ``two_sided``)."""
        key = (mode, two_sided)
        if key not in self._inputs:
            camera = self.scene.camera
            to_eye = camera.basis()[2] if camera.orthographic else None
            self._inputs[key] = shading_inputs(self.geometry, self.visibility, mode, camera.position, two_sided, to_eye)
        return self._inputs[key]

    def surface(self, mode: str) -> texturing.SurfaceUVs:
        """The UVs and footprints at the mode's evaluation points (cached)."""
        if mode not in self._surfaces:
            self._surfaces[mode] = texturing.evaluation_uvs(self.geometry, self.visibility, mode, self.scene.camera,
                                                            stratified_offsets(self.scene.settings.spp))
        return self._surfaces[mode]

    def tangent_frames(self, mode: str) -> np.ndarray:
        """(E, 4) tangents with handedness at the mode's evaluation points (cached)."""
        key = ("tangents", mode)
        if key not in self._surfaces:
            self._surfaces[key] = texturing.evaluation_tangents(self.geometry, self.visibility, mode)
        return self._surfaces[key]

    def textured(self, inputs: kernels.GBuffer, materials, table, mode: str):
        """(GBuffer, MaterialTable, TexturedShading or None): the inputs with ``materials``' textures applied."""
        textures = self.textures if materials is self.geometry.materials else \
            texturing.pack_material_textures(materials)
        if textures is None:
            return inputs, table, None
        texturing.ensure_uvs(self.geometry)
        frames = self.tangent_frames(mode) if textures.perturbs_normals else None
        shading = texturing.textured_shading(table, textures, inputs.material_ids, inputs.normals, self.surface(mode),
                                             frames)
        return (kernels.GBuffer(inputs.points, shading.normals, shading.material_ids, inputs.back_facing),
                shading.materials, shading)

    def shading_settings(self, settings) -> kernels.ShadingSettings:
        return shading_settings(self.scene.camera, settings)

    def render(self, *, lights=None, materials=None, settings=None, aovs: bool = False) -> IntegratorResult:
        """Shade the cached G-buffer; ``lights``, ``materials`` (list, same order as
        ``self.geometry.materials``) and ``settings`` replace the scene's for this call."""
        settings = settings or self.scene.settings
        if settings.spp != self.scene.settings.spp:
            raise ValueError("spp changes visibility: build a new LocalRenderer")
        lights = self.scene.lights if lights is None else lights
        materials = self.geometry.materials if materials is None else materials
        mode = settings.shading
        inputs = self.inputs(mode, settings.two_sided)
        eye = np.asarray(self.scene.camera.position)
        light_table = kernels.light_table(lights)
        material_table = kernels.material_table(materials)
        inputs, material_table, _ = self.textured(inputs, materials, material_table, mode)
        shading = self.shading_settings(settings)
        background = np.asarray(settings.background, dtype=np.float64)
        if not aovs:
            colours = kernels.shade_gbuffer(inputs, eye, light_table, material_table, shading)
            image = resolve(gather(colours, self.geometry, self.visibility, mode), self.visibility, background)
            return IntegratorResult(image=image, aovs={}, spp=settings.spp, interrupted=False)
        buffers = kernels.shade_points_with_aovs(inputs.points, inputs.normals, inputs.material_ids,
                                                 inputs.back_facing, eye, light_table, material_table, shading)
        image = resolve(gather(buffers.beauty, self.geometry, self.visibility, mode), self.visibility, background)
        term = lambda values: resolve(gather(values, self.geometry, self.visibility, mode), self.visibility, 0.0)  # noqa: E731
        result = {"emission": term(buffers.emission), "global_ambient": term(buffers.global_ambient)}
        coverage = resolve(np.ones(self.visibility.covered_count), self.visibility, 0.0)
        result["background"] = ((1.0 - coverage)[..., None] * background).astype(np.float32)
        for k in range(len(lights)):
            result[f"light{k}.ambient"] = term(buffers.ambient[k])
            result[f"light{k}.diffuse"] = term(buffers.diffuse[k])
            result[f"light{k}.specular"] = term(buffers.specular[k])
            result[f"light{k}.spot"] = term(buffers.spot[k])
            result[f"light{k}.attenuation"] = term(buffers.attenuation[k])
        result.update(self.geometry_aovs())
        return IntegratorResult(image=image, aovs=result, spp=settings.spp, interrupted=False)

    def for_scene(self, scene, materials) -> "LocalRenderer":
        """This renderer's visibility and caches for ``scene``, which differs from its own only in lights,
        materials and render settings (the same camera, spp and objects); ``materials`` replace
        ``self.geometry.materials`` one for one. For editors that re-shade one scene many times."""
        if scene.camera != self.scene.camera or scene.settings.spp != self.scene.settings.spp:
            raise ValueError("the camera and spp change visibility: build a new LocalRenderer")
        if len(materials) != len(self.geometry.materials):
            raise ValueError(f"{len(materials)} materials for {len(self.geometry.materials)} slots")
        view = copy.copy(self)
        view.scene, view.geometry = scene, copy.copy(self.geometry)
        view.geometry.materials = list(materials)
        return view

    def geometry_aovs(self) -> dict:
        """normal, depth and position buffers (pixel averages over covered samples)."""
        samples = self.visibility
        inputs = self.inputs("phong", two_sided=False)
        normals = inputs.normals / np.maximum(np.linalg.norm(inputs.normals, axis=1, keepdims=True), 1e-30)
        coverage = resolve(np.ones(samples.covered_count), samples, 0.0)
        backward = self.scene.camera.basis()[2]
        depth = (np.asarray(self.scene.camera.position) - samples.hit_points) @ backward   # either projection
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = lambda values: resolve(values, samples, 0.0) / (coverage if values.ndim == 1 else coverage[..., None])  # noqa: E731
            depth_image = np.where(coverage > 0, mean(depth), np.inf).astype(np.float32)
            normal_image = np.nan_to_num(mean(normals)).astype(np.float32)
            position_image = np.nan_to_num(mean(samples.hit_points)).astype(np.float32)
        return {"normal": normal_image, "depth": depth_image, "position": position_image}


def render_local(scene, *, aovs: bool = False, progress: Optional[Callable] = None) -> IntegratorResult:
    """Render ``scene`` with the local model (see :class:`LocalRenderer`).

    ``progress(done, 2)`` is called before visibility, before shading and at the end.
    """
    report = progress or (lambda done, total: None)
    report(0, 2)
    renderer = LocalRenderer(scene)
    report(1, 2)
    result = renderer.render(aovs=aovs)
    report(2, 2)
    return result
