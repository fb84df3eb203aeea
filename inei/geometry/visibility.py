"""Primary visibility: the nearest triangle along every camera sample's ray.

Two interchangeable methods give the same :class:`Hits`:

``"raster"`` (the default, faster)
    z-buffer rasterisation (:mod:`inei.geometry.raster`), then each covered sample's ray
    against its face, so t, u and v are those of a ray caster;
``"embree"``
    ray casting with Embree through ``embreex`` (:class:`RayCaster`).

They agree on the face of all but a few samples on silhouettes and shared edges, where
each resolves the tie its own way. On a full frame of camera rays rasterising is several
times faster than Embree, even with Embree's rays split over threads (figures in
``docs/performance.md``, from ``bench/local_kernels.py``).

:class:`RayCaster` also answers batches of arbitrary rays from Python (nearest hit,
occlusion); the integrators that trace rays beyond the camera's (path, Whitted, AO) do so
inside compiled code instead, through :mod:`inei.geometry.embree` or :mod:`inei.geometry.bvh`.
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import raster
from ..workers import run_workers, share
from .raster import readonly

METHODS = ("raster", "embree")
DEFAULT_METHOD = "raster"
# Embree's "no hit" distance (embreex's default tfar).
EMBREE_NO_HIT = 1e37
# Rays per chunk when RayCaster splits a call over threads.
RAYS_PER_CHUNK = 1 << 16


@dataclass
class Hits:
    """The nearest hit of every sample, ``(S, H, W)`` arrays.

    Attributes
    ----------
    face_id : (S, H, W) int32
        Triangle index, −1 where the ray hits nothing.
    t : (S, H, W) float32
        Distance along the unit ray from the camera (inf where nothing is hit).
    u, v : (S, H, W) float32
        Barycentrics: the hit is (1 − u − v) a + u b + v c for the face's corners a, b, c.
    """

    face_id: np.ndarray
    t: np.ndarray
    u: np.ndarray
    v: np.ndarray

    @property
    def shape(self) -> tuple:
        return self.face_id.shape

    def covered(self) -> np.ndarray:
        """Flat indices ``(C,)`` int64 of the samples that hit a triangle."""
        return np.flatnonzero(self.face_id.reshape(-1) >= 0)


def primary_hits(positions, faces, camera, sample_offsets=((0.5, 0.5),), method: str = DEFAULT_METHOD) -> Hits:
    """The nearest triangle along every sample's camera ray.

    Parameters
    ----------
    positions : (V, 3) float
        World-space vertex positions.
    faces : (F, 3) int
        Vertex indices per triangle.
    camera : Camera
    sample_offsets : (S, 2) float
        Sub-pixel sample positions, as for :meth:`Camera.ray_directions`.
    method : {"raster", "embree"}

    Returns
    -------
    Hits
        ``(S, H, W)`` face ids, t, u and v.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    offsets = np.asarray(sample_offsets, np.float64).reshape(-1, 2)
    shape = (len(offsets), camera.height, camera.width)
    faces = np.asarray(faces).reshape(-1, 3)
    if len(faces) == 0:
        return Hits(np.full(shape, -1, np.int32), np.full(shape, np.inf, np.float32),
                    np.zeros(shape, np.float32), np.zeros(shape, np.float32))
    if method == "raster":
        face_id = raster.rasterize(positions, faces, camera, offsets)
        t, u, v = raster.exact_hits(face_id, positions, faces, camera, offsets)
        return Hits(face_id, t, u, v)
    directions = camera.ray_directions(offsets).reshape(-1, 3)
    origins = camera.ray_origins(offsets).reshape(-1, 3)
    face_id, t, u, v = RayCaster(positions, faces).intersect(origins, directions)
    return Hits(face_id.reshape(shape), t.reshape(shape), u.reshape(shape), v.reshape(shape))


# --- per-sample surface data ---------------------------------------------------------------

@njit(cache=True, nogil=True, error_model="numpy", no_cfunc_wrapper=True)
def _interpolate(worker, worker_count, values, faces, face_id, u, v, index, out):
    """out[m] = (1 − u − v) values[a] + u values[b] + v values[c] at sample index[m] (one worker's share)."""
    start, stop = share(worker, worker_count, index.shape[0])
    for m in range(start, stop):
        n = index[m]
        f = face_id[n]
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        u_n, v_n = np.float64(u[n]), np.float64(v[n])
        w_n = 1.0 - u_n - v_n
        out[m, 0] = w_n * values[a, 0] + u_n * values[b, 0] + v_n * values[c, 0]
        out[m, 1] = w_n * values[a, 1] + u_n * values[b, 1] + v_n * values[c, 1]
        out[m, 2] = w_n * values[a, 2] + u_n * values[b, 2] + v_n * values[c, 2]


@njit(cache=True, nogil=True, error_model="numpy", no_cfunc_wrapper=True)
def _seen_from_behind(worker, worker_count, positions, faces, face_id, points, index, eye, out):
    """out[m]: the face's geometric (counter-clockwise) normal points away from the eye (one worker's share)."""
    start, stop = share(worker, worker_count, index.shape[0])
    for m in range(start, stop):
        f = face_id[index[m]]
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        e1_x, e1_y, e1_z = positions[b, 0] - positions[a, 0], positions[b, 1] - positions[a, 1], \
            positions[b, 2] - positions[a, 2]
        e2_x, e2_y, e2_z = positions[c, 0] - positions[a, 0], positions[c, 1] - positions[a, 1], \
            positions[c, 2] - positions[a, 2]
        n_x = e1_y * e2_z - e1_z * e2_y
        n_y = e1_z * e2_x - e1_x * e2_z
        n_z = e1_x * e2_y - e1_y * e2_x
        out[m] = (n_x * (eye[0] - points[m, 0]) + n_y * (eye[1] - points[m, 1])
                  + n_z * (eye[2] - points[m, 2])) < 0.0


def _index(hits: Hits, index) -> np.ndarray:
    return readonly(hits.covered() if index is None else index, np.int64).reshape(-1)


def _interpolated(hits: Hits, values, faces, index, dtype) -> np.ndarray:
    index = _index(hits, index)
    out = np.empty((len(index), 3), dtype)
    run_workers(_interpolate, len(index), readonly(values, np.float64).reshape(-1, 3),
                readonly(faces, np.int32).reshape(-1, 3),
                *(readonly(array, array.dtype).reshape(-1) for array in (hits.face_id, hits.u, hits.v)), index, out)
    return out


def hit_points(hits: Hits, positions, faces, index=None, dtype=np.float32) -> np.ndarray:
    """World positions ``(C, 3)`` of the samples ``index`` (flat; default :meth:`Hits.covered`).

    The point (1 − u − v) a + u b + v c lies exactly on its face.
    """
    return _interpolated(hits, positions, faces, index, dtype)


def interpolate_normals(hits: Hits, vertex_normals, faces, index=None, dtype=np.float32) -> np.ndarray:
    """Vertex normals interpolated at the samples ``index``, ``(C, 3)``, not renormalised."""
    return _interpolated(hits, vertex_normals, faces, index, dtype)


def back_facing(hits: Hits, positions, faces, points, eye, index=None) -> np.ndarray:
    """``(C,)`` bool: the samples whose face is seen from behind (its normal points away
    from ``eye``); ``points`` are their :func:`hit_points`."""
    index = _index(hits, index)
    out = np.empty(len(index), np.bool_)
    run_workers(_seen_from_behind, len(index), readonly(positions, np.float64).reshape(-1, 3),
                readonly(faces, np.int32).reshape(-1, 3), readonly(hits.face_id, np.int32).reshape(-1),
                readonly(points, np.float32).reshape(-1, 3), index, readonly(eye, np.float64), out)
    return out


def seen_from_behind(positions, faces, face_ids, points, eye) -> np.ndarray:
    """``(C,)`` bool, in NumPy: whether each face ``face_ids[m]``'s geometric (counter-clockwise)
    normal points away from ``eye`` at ``points[m]``.

    The rule of :func:`back_facing`'s kernel, for a few thousand samples (the one-sided
    lighting check's coarse image), where compiling the kernel would cost more than it saves.
    """
    corners = np.asarray(positions, np.float64)[np.asarray(faces)[np.asarray(face_ids)]]    # (C, 3, 3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    to_eye = np.asarray(eye, np.float64) - np.asarray(points, np.float64)
    return np.einsum("mc,mc->m", normals, to_eye) < 0.0


# --- Embree ------------------------------------------------------------------------------

class RayCaster:
    """Ray queries against a triangle mesh with Embree (through ``embreex``).

    Embree works in float32. Rays start at t = 0 (offset origins off surfaces yourself).
    One ``EmbreeScene.run`` call is single-threaded, but embreex releases the GIL while it
    traces, so calls with more than ``RAYS_PER_CHUNK`` rays are split into chunks traced on
    a pool of ``threads`` threads (the speed-up on 2 cores is in ``docs/performance.md``).

    Parameters
    ----------
    positions : (V, 3) float
    faces : (F, 3) int
    threads : int or None
        Threads for large calls (default: the CPU count).
    """

    def __init__(self, positions, faces, threads=None):
        try:
            from embreex import mesh_construction, rtcore_scene
        except ImportError as error:  # pragma: no cover - embreex is a dependency
            raise ImportError("RayCaster needs embreex (pip install embreex)") from error
        self.positions = np.ascontiguousarray(positions, np.float32).reshape(-1, 3)
        self.faces = np.ascontiguousarray(faces, np.int32).reshape(-1, 3)
        self.threads = threads or os.cpu_count() or 1
        self._scene = rtcore_scene.EmbreeScene()
        self._mesh = mesh_construction.TriangleMesh(self._scene, self.positions, self.faces)
        self._pool = None

    def _map(self, function, *arrays):
        """function(*chunk) over chunks of the rays, on the thread pool when there are many."""
        count = len(arrays[0])
        if count <= RAYS_PER_CHUNK or self.threads == 1:
            return [function(*arrays)]
        if self._pool is None:
            self._pool = ThreadPoolExecutor(self.threads, thread_name_prefix="embree")
        chunks = [tuple(array[start:start + RAYS_PER_CHUNK] for array in arrays)
                  for start in range(0, count, RAYS_PER_CHUNK)]
        return list(self._pool.map(lambda chunk: function(*chunk), chunks))

    @staticmethod
    def _rays(origins, directions, tmax):
        directions = np.ascontiguousarray(directions, np.float32).reshape(-1, 3)
        origins = np.ascontiguousarray(np.broadcast_to(np.asarray(origins, np.float32), directions.shape))
        tmax = np.full(len(directions), EMBREE_NO_HIT, np.float32) if tmax is None else np.ascontiguousarray(
            np.broadcast_to(np.minimum(np.asarray(tmax, np.float64), EMBREE_NO_HIT), (len(directions),)),
            np.float32)
        return origins, directions, tmax

    def intersect(self, origins, directions, tmax=None):
        """Nearest hits of rays ``origins + t·directions``, 0 < t < tmax.

        Parameters
        ----------
        origins : (N, 3) or (3,) float
        directions : (N, 3) float
            Need not be unit; t is in units of their length.
        tmax : float or (N,) float, optional

        Returns
        -------
        face_id : (N,) int32
            −1 for a miss.
        t, u, v : (N,) float32
            Distance and barycentrics ((1 − u − v) a + u b + v c); inf, 0, 0 for a miss.
        """
        origins, directions, tmax = self._rays(origins, directions, tmax)

        def trace(o, d, far):
            result = self._scene.run(o, d, dists=far.copy(), output=1)
            return result["primID"], result["tfar"], result["u"], result["v"]

        parts = self._map(trace, origins, directions, tmax)
        face_id, t, u, v = (np.concatenate([part[i] for part in parts]) for i in range(4))
        miss = face_id < 0
        face_id = face_id.astype(np.int32)
        t = np.where(miss, np.inf, t).astype(np.float32)
        u[miss], v[miss] = 0.0, 0.0
        return face_id, t, u.astype(np.float32), v.astype(np.float32)

    def occluded(self, origins, directions, tmax=None) -> np.ndarray:
        """``(N,)`` bool: whether anything lies on each ray for 0 < t < tmax."""
        origins, directions, tmax = self._rays(origins, directions, tmax)

        def trace(o, d, far):
            return self._scene.run(o, d, dists=far.copy(), query="OCCLUDED")

        return np.concatenate(self._map(trace, origins, directions, tmax)) >= 0

    def close(self):
        """Stop the thread pool (it restarts on the next large call)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
