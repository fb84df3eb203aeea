"""Numba pieces every compiled integrator shares: camera rays, scene queries, hit records.

A scene query asks the triangle tracer (Embree through its C API, :class:`EmbreeTracer`,
or numba's own BVH, :class:`BVHTracer`; the choice is made when a kernel is compiled for
the tracer's type) and tests the analytic area lights (rect, disk, sphere), which are
few, one by one.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from ..geometry.bvh import NO_HIT, TRAVERSAL_STACK_SIZE, any_hit, closest_hit
from ..geometry.embree import QUERY_COUNT, embree_any_hit, embree_closest_hit, new_ray_record
from ..inlined import inlined
from ..lights.dispatch import NO_SHAPE, any_shape, nearest_shape
from ..vecmath import FASTMATH, add, dot, neg, normalize, scale

EmbreeTracer = namedtuple("EmbreeTracer", ["scene", "intersect", "occlude"])
EmbreeTracer.__doc__ = """Triangle queries by Embree: the RTCScene address, rtcIntersect1 and rtcOccluded1.

Embree's primID is the row of the kernel's ``triangles`` array.
"""
BVHTracer = namedtuple("BVHTracer", ["node_bounds", "node_child", "node_count", "triangles"])
BVHTracer.__doc__ = """Triangle queries by numba's BVH (:mod:`inei.geometry.bvh`): the fields of its
:class:`~inei.geometry.bvh.BVHArrays` (a flat tuple, as parallel kernels need), whose leaf
order is the order of the kernel's ``triangles`` array."""



@njit(cache=True)
def new_scratch():
    """Per-thread scratch space of the ray queries: (BVH stack, Embree ray words, floats)."""
    words, floats = new_ray_record()
    return np.empty(TRAVERSAL_STACK_SIZE, np.int32), words, floats


@inlined(fastmath=FASTMATH)
def camera_ray(camera, x, y, jitter_x, jitter_y, width, height):
    """Origin and unit direction through raster point (x + jitter_x, y + jitter_y).

    ``camera`` is :func:`inei.integrators.packed.camera_array`; the same mapping as
    :meth:`inei.camera.Camera.ray_directions`.
    """
    ndc_x = (x + jitter_x) / width * 2.0 - 1.0
    ndc_y = 1.0 - (y + jitter_y) / height * 2.0
    plane = (ndc_x * camera[3] + ndc_y * camera[6], ndc_x * camera[4] + ndc_y * camera[7],
             ndc_x * camera[5] + ndc_y * camera[8])
    if camera[12] > 0.0:   # orthographic: from the image plane, along forward
        return (camera[0] + plane[0], camera[1] + plane[1], camera[2] + plane[2]), (camera[9], camera[10], camera[11])
    d = (camera[9] + plane[0], camera[10] + plane[1], camera[11] + plane[2])
    return (camera[0], camera[1], camera[2]), normalize(d)


def closest_triangle(tracer, o, d, t_max, stack, words, floats):
    """Nearest triangle hit ``(t, triangle, u, v)`` in (0, t_max); dispatched on the tracer's type."""


def any_triangle(tracer, o, d, t_max, stack, words, floats):
    """Whether a triangle is hit in (0, t_max); dispatched on the tracer's type."""


def _is_embree(tracer) -> bool:
    return isinstance(tracer, types.BaseNamedTuple) and tracer.instance_class is EmbreeTracer


@overload(closest_triangle, inline="always")
def _closest_triangle(tracer, o, d, t_max, stack, words, floats):
    # Chosen when the kernel is compiled, so each backend's kernel holds only its own code.
    if _is_embree(tracer):
        def embree_impl(tracer, o, d, t_max, stack, words, floats):
            return embree_closest_hit(tracer.intersect, tracer.scene, words, floats, o, d, t_max)
        return embree_impl

    def bvh_impl(tracer, o, d, t_max, stack, words, floats):
        return closest_hit(tracer, o[0], o[1], o[2], d[0], d[1], d[2], 0.0, t_max, stack)
    return bvh_impl


@overload(any_triangle, inline="always")
def _any_triangle(tracer, o, d, t_max, stack, words, floats):
    if _is_embree(tracer):
        def embree_impl(tracer, o, d, t_max, stack, words, floats):
            return embree_any_hit(tracer.occlude, tracer.scene, words, floats, o, d, t_max)
        return embree_impl

    def bvh_impl(tracer, o, d, t_max, stack, words, floats):
        return any_hit(tracer, o[0], o[1], o[2], d[0], d[1], d[2], 0.0, t_max, stack)
    return bvh_impl


@inlined(fastmath=FASTMATH)
def intersect_scene(tracer, lights, o, d, t_max, stack, words, floats):
    """Nearest hit along o + t d, t in (0, t_max): ``(t, triangle, u, v, shape)``.

    ``triangle`` (a row of the kernel's ``triangles``) is NO_HIT unless a triangle is
    nearest; ``shape`` is the analytic light hit (its row in ``lights``), NO_SHAPE otherwise; t = inf when
    nothing is hit. Counts the query in ``words[QUERY_COUNT]``.
    """
    words[QUERY_COUNT] += 1
    t, tri, u, v = closest_triangle(tracer, o, d, t_max, stack, words, floats)
    t_shape, shape = nearest_shape(lights.shapes, lights, o, d, min(t, t_max))
    if shape != NO_SHAPE:
        t, tri = t_shape, NO_HIT
    return t, tri, u, v, shape


@inlined(fastmath=FASTMATH)
def occluded(tracer, lights, o, d, t_max, stack, words, floats):
    """Whether anything lies on o + t d for t in (0, t_max): a triangle or an analytic light (counted as
    :func:`intersect_scene`'s queries are)."""
    words[QUERY_COUNT] += 1
    if any_shape(lights.shapes, lights, o, d, t_max):
        return True
    return any_triangle(tracer, o, d, t_max, stack, words, floats)


@inlined(fastmath=FASTMATH)
def surface_at(tris, geometric_normals, normals, tri, u, v):
    """Hit point, geometric normal (by the winding) and shading normal of a triangle hit.

    ``tris`` is the (T, 3, 3) v0/e1/e2 array, ``geometric_normals`` the (T, 3) unit normals
    e1 × e2 / |e1 × e2|, ``normals`` the (T, 3, 3) corner normals.
    """
    p = (tris[tri, 0, 0] + u * tris[tri, 1, 0] + v * tris[tri, 2, 0],
         tris[tri, 0, 1] + u * tris[tri, 1, 1] + v * tris[tri, 2, 1],
         tris[tri, 0, 2] + u * tris[tri, 1, 2] + v * tris[tri, 2, 2])
    ng = (float(geometric_normals[tri, 0]), float(geometric_normals[tri, 1]), float(geometric_normals[tri, 2]))
    w = 1.0 - u - v
    ns = normalize((w * normals[tri, 0, 0] + u * normals[tri, 1, 0] + v * normals[tri, 2, 0],
                    w * normals[tri, 0, 1] + u * normals[tri, 1, 1] + v * normals[tri, 2, 1],
                    w * normals[tri, 0, 2] + u * normals[tri, 1, 2] + v * normals[tri, 2, 2]))
    if dot(ns, ng) <= 0.0:   # missing or inconsistent vertex normals
        ns = ng
    return p, ng, ns


@inlined(fastmath=FASTMATH)
def offset_origin(p, ng, direction, epsilon):
    """``p`` moved by ``epsilon`` along ±ng, to the side ``direction`` leaves to."""
    if dot(direction, ng) < 0.0:
        return add(p, scale(ng, -epsilon))
    return add(p, scale(ng, epsilon))


@inlined(fastmath=FASTMATH)
def flip_to(n, w):
    """``n`` or −n, whichever lies on the side of ``w``."""
    if dot(n, w) < 0.0:
        return neg(n)
    return n
