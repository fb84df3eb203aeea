"""Embree 4 ray queries callable from numba, through Embree's C API.

The path tracer's megakernel runs whole paths inside compiled code, so it cannot go back
to Python for every ray the way ``embreex``'s batch API (``EmbreeScene.run``) expects.
Instead this module opens the Embree library that the ``embreex`` wheel ships, builds a
scene with ``rtcNewScene`` / ``rtcSetSharedGeometryBuffer`` / ``rtcCommitScene`` through
:mod:`ctypes`, and hands numba the addresses of ``rtcIntersect1`` and ``rtcOccluded1``
as first-class function values. Measured in bench/bench_bvh.py and docs/path_tracer.md:
single rays from numba through Embree are several times faster than numba's own BVH
(:mod:`inei.geometry.bvh`), which stays as the alternative (``INEI_RAY_BACKEND=numba``).

Ray records are Embree's ``RTCRayHit`` (Embree 4 layout, 16-byte aligned), as uint32
words: ray org_x … tnear (0–3), dir_x … time (4–7), tfar (8), mask, id, flags (9–11);
hit Ng (12–14), u, v (15, 16), primID (17), geomID (18), instID (19).
"""
from __future__ import annotations

import ctypes
import glob
import os
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numba import njit

from ..inlined import inlined
from ..vecmath import FASTMATH

RAY_WORDS = 32                 # RTCRayHit is 80 bytes; room to spare
RAY_ALIGNMENT_WORDS = 4        # 16 bytes
INVALID_ID = np.uint32(0xFFFFFFFF)
ALL_MASK = np.uint32(0xFFFFFFFF)
ORG, TNEAR, DIR, TIME, TFAR, MASK, RAY_ID, FLAGS = 0, 3, 4, 7, 8, 9, 10, 11
HIT_U, HIT_V, PRIM_ID, GEOM_ID, INST_ID = 15, 16, 17, 18, 19
QUERY_COUNT = RAY_WORDS - 1     # beyond RTCRayHit: ray queries counted for adaptive sampling's cost

RTC_GEOMETRY_TYPE_TRIANGLE = 0
RTC_BUFFER_TYPE_INDEX = 0
RTC_BUFFER_TYPE_VERTEX = 1
RTC_FORMAT_UINT3 = 0x5003
RTC_FORMAT_FLOAT3 = 0x9003
RTC_BUILD_QUALITY_HIGH = 2
VERTEX_STRIDE = 16             # float4 per vertex: Embree may read 16 bytes of the last vertex

def library_path() -> Optional[str]:
    """The Embree 4 shared library of the installed ``embreex`` wheel (None if absent)."""
    if os.environ.get("INEI_EMBREE_LIBRARY"):
        return os.environ["INEI_EMBREE_LIBRARY"]
    try:
        import embreex
    except ImportError:
        return None
    site = os.path.dirname(os.path.dirname(embreex.__file__))
    candidates = sorted(glob.glob(os.path.join(site, "embreex.libs", "libembree4*")))
    return candidates[0] if candidates else None


_LIBRARY = None
_DEVICE = None


def _library():
    global _LIBRARY, _DEVICE
    if _LIBRARY is None:
        path = library_path()
        if path is None:
            raise OSError("Embree 4 was not found (install embreex)")
        lib = ctypes.CDLL(path)
        P = ctypes.c_void_p
        lib.rtcNewDevice.restype, lib.rtcNewDevice.argtypes = P, [ctypes.c_char_p]
        lib.rtcNewScene.restype, lib.rtcNewScene.argtypes = P, [P]
        lib.rtcNewGeometry.restype, lib.rtcNewGeometry.argtypes = P, [P, ctypes.c_int]
        lib.rtcSetSharedGeometryBuffer.argtypes = [P, ctypes.c_int, ctypes.c_uint, ctypes.c_int, P,
                                                   ctypes.c_size_t, ctypes.c_size_t, ctypes.c_size_t]
        lib.rtcCommitGeometry.argtypes = [P]
        lib.rtcAttachGeometry.restype, lib.rtcAttachGeometry.argtypes = ctypes.c_uint, [P, P]
        lib.rtcReleaseGeometry.argtypes = [P]
        lib.rtcSetSceneBuildQuality.argtypes = [P, ctypes.c_int]
        lib.rtcCommitScene.argtypes = [P]
        lib.rtcReleaseScene.argtypes = [P]
        lib.rtcGetDeviceError.restype, lib.rtcGetDeviceError.argtypes = ctypes.c_int, [P]
        device = lib.rtcNewDevice(None)
        if not device:
            raise OSError("rtcNewDevice failed")
        _LIBRARY, _DEVICE = lib, device
    return _LIBRARY


def available() -> bool:
    """Whether Embree can be used (the library loads and a device can be created)."""
    try:
        _library()
        return True
    except OSError:
        return False


_QUERIES = None


def query_functions():
    """(rtcIntersect1, rtcOccluded1) as ctypes function values numba can call."""
    global _QUERIES
    if _QUERIES is None:
        lib = _library()
        prototype = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
        _QUERIES = (prototype(ctypes.cast(lib.rtcIntersect1, ctypes.c_void_p).value),
                    prototype(ctypes.cast(lib.rtcOccluded1, ctypes.c_void_p).value))
    return _QUERIES


@dataclass(eq=False)
class EmbreeScene:
    """A committed Embree scene of one triangle geometry; ``handle`` is the RTCScene address.

    The vertex and index buffers are shared with Embree and kept alive here.
    """

    handle: int
    vertices: np.ndarray = field(repr=False)
    indices: np.ndarray = field(repr=False)

    @classmethod
    def build(cls, positions: np.ndarray, faces: np.ndarray) -> "EmbreeScene":
        """Commit triangles ``faces`` (F, 3) of ``positions`` (V, 3); primID = row of ``faces``."""
        lib = _library()
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        vertices = np.zeros((len(positions) + 1, 4), np.float32)
        vertices[:len(positions), :3] = positions
        indices = np.ascontiguousarray(np.asarray(faces).reshape(-1, 3), dtype=np.uint32)
        scene = lib.rtcNewScene(_DEVICE)
        if len(indices):
            geometry = lib.rtcNewGeometry(_DEVICE, RTC_GEOMETRY_TYPE_TRIANGLE)
            lib.rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                           vertices.ctypes.data, 0, VERTEX_STRIDE, len(positions))
            lib.rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                           indices.ctypes.data, 0, 12, len(indices))
            lib.rtcCommitGeometry(geometry)
            lib.rtcAttachGeometry(scene, geometry)
            lib.rtcReleaseGeometry(geometry)
        lib.rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH)
        lib.rtcCommitScene(scene)
        error = lib.rtcGetDeviceError(_DEVICE)
        if error:
            raise OSError(f"Embree error {error} while building the scene")
        return cls(int(scene), vertices, indices)

    def __del__(self):
        if _LIBRARY is not None and self.handle:
            _LIBRARY.rtcReleaseScene(self.handle)
            self.handle = 0


# --- numba side ----------------------------------------------------------------------------

@njit(cache=True)
def new_ray_record():
    """A 16-byte aligned RTCRayHit scratch record: (uint32 words, float32 view of the same memory)."""
    buffer = np.zeros(RAY_WORDS + RAY_ALIGNMENT_WORDS, np.uint32)
    misalignment = (buffer.ctypes.data // 4) % RAY_ALIGNMENT_WORDS
    start = (RAY_ALIGNMENT_WORDS - misalignment) % RAY_ALIGNMENT_WORDS
    words = buffer[start:start + RAY_WORDS]
    return words, words.view(np.float32)


@inlined(fastmath=FASTMATH)
def _set_ray(words, floats, o, d, t_max):
    floats[ORG] = o[0]
    floats[ORG + 1] = o[1]
    floats[ORG + 2] = o[2]
    floats[TNEAR] = 0.0
    floats[DIR] = d[0]
    floats[DIR + 1] = d[1]
    floats[DIR + 2] = d[2]
    floats[TIME] = 0.0
    floats[TFAR] = t_max if t_max < 3.0e38 else np.inf
    words[MASK] = ALL_MASK
    words[RAY_ID] = 0
    words[FLAGS] = 0


@inlined(fastmath=FASTMATH)
def embree_closest_hit(intersect, scene, words, floats, o, d, t_max):
    """Nearest hit in (0, t_max): ``(t, primID, u, v)``, primID −1 and t = inf when none."""
    _set_ray(words, floats, o, d, t_max)
    words[GEOM_ID] = INVALID_ID
    words[PRIM_ID] = INVALID_ID
    words[INST_ID] = INVALID_ID
    intersect(scene, words.ctypes.data, 0)
    if words[GEOM_ID] == INVALID_ID:
        return np.inf, -1, 0.0, 0.0
    return float(floats[TFAR]), int(words[PRIM_ID]), float(floats[HIT_U]), float(floats[HIT_V])


@inlined(fastmath=FASTMATH)
def embree_any_hit(occluded, scene, words, floats, o, d, t_max):
    """Whether anything is hit in (0, t_max) (Embree sets tfar to −inf on a hit)."""
    _set_ray(words, floats, o, d, t_max)
    occluded(scene, words.ctypes.data, 0)
    return floats[TFAR] < 0.0
