"""Mesa's fixed-function lighting as an oracle: lit vertex colours from real OpenGL.

Run as a script in its own process (``python tests/oracles/mesa_lighting.py < cases.json``)
so that ``PYOPENGL_PLATFORM=osmesa`` never leaks into a process that uses EGL. It reads a
JSON document ``{"cases": [...]}`` on stdin and writes ``{"results": [...], "info": {...}}``
on stdout, one result per case, in order.

The harness knows nothing about inei: every case is given in OpenGL's own terms, and the
caller does the mapping. A case is a dict with

``lights``
    up to ``GL_MAX_LIGHTS`` dicts: ``position`` (4,), ``ambient``/``diffuse``/``specular`` (4,),
    ``spot_direction`` (3,), ``spot_exponent``, ``spot_cutoff`` (degrees),
    ``attenuation`` (constant, linear, quadratic).
``front``, ``back``
    materials for ``glMaterial(GL_FRONT/GL_BACK, ...)``: ``ambient``, ``diffuse``,
    ``specular``, ``emission`` (4,) and ``shininess``; ``back`` may be null (same as front).
``global_ambient`` (4,), ``local_viewer``, ``two_side``, ``separate_specular``
    the light model (``GL_LIGHT_MODEL_*``).
``clamp``
    ``glClampColor(GL_CLAMP_VERTEX_COLOR, ...)``, and the same for the fragment and read
    clamps. Mesa 22.3 ignores ``GL_CLAMP_FRAGMENT_COLOR`` when rendering into OSMesa's float
    buffer, so in ``pixels`` mode the final clamp comes from ``GL_CLAMP_READ_COLOR`` at
    ``glReadPixels``: the clamp a fixed-point colour buffer applies when it is written.
``primitive``
    ``"points"`` or ``"triangles"`` (consecutive vertex triples, counter-clockwise = front).
``positions``, ``normals``
    (n, 3) eye-space vertex data; modelview is the identity, so eye space is world space and
    the eye sits at the origin looking down −z.
``readback``
    ``"feedback"``: ``glRenderMode(GL_FEEDBACK)`` with ``GL_3D_COLOR`` reports each lit vertex
    colour (the primary colour only: the secondary colour is added at rasterisation).
    ``"pixels"`` (points only): each vertex is drawn as a 1-pixel point into a float RGBA
    framebuffer and read back, which includes the colour sum of the separate specular colour.
    ``"pixels8"``: the same into an 8-bit RGBA buffer (quantised; cross-checks the final clamp
    without the read clamp).

A result is ``{"colors": (n, 4), "window": (n, 3)}`` (window coordinates from feedback, so
the caller can check that no vertex was clipped or reordered).
"""
from __future__ import annotations

import ctypes
import json
import os
import sys

os.environ["PYOPENGL_PLATFORM"] = "osmesa"

import numpy as np  # noqa: E402
from OpenGL import GL, osmesa  # noqa: E402
from OpenGL.raw.GL.VERSION import GL_1_0 as raw_gl  # noqa: E402

# A compatibility context of at least GL 3.0 is needed for glClampColor.
CONTEXT_VERSION = (3, 0)
# Orthographic view volume, eye space: x, y, z all in [-VIEW_EXTENT, VIEW_EXTENT].
VIEW_EXTENT = 10.0
FEEDBACK_VIEWPORT = 256
# Floats in one GL_3D_COLOR vertex record: x, y, z, r, g, b, a.
FLOATS_PER_VERTEX = 7


def create_context():
    """An OSMesa compatibility context (GL >= 3.0) with a float RGBA colour buffer."""
    attributes = [osmesa.OSMESA_FORMAT, osmesa.OSMESA_RGBA,
                  osmesa.OSMESA_DEPTH_BITS, 0,
                  osmesa.OSMESA_PROFILE, osmesa.OSMESA_COMPAT_PROFILE,
                  osmesa.OSMESA_CONTEXT_MAJOR_VERSION, CONTEXT_VERSION[0],
                  osmesa.OSMESA_CONTEXT_MINOR_VERSION, CONTEXT_VERSION[1], 0]
    context = osmesa.OSMesaCreateContextAttribs((ctypes.c_int * len(attributes))(*attributes), None)
    if not context:
        raise RuntimeError("OSMesaCreateContextAttribs failed: no GL >= 3.0 compatibility context")
    return context


class Framebuffer:
    """A colour buffer OSMesa renders into: float32 or 8-bit RGBA."""

    def __init__(self, width: int, height: int, dtype):
        self.width, self.height = width, height
        self.pixels = np.zeros((height, width, 4), dtype=dtype)
        self.gl_type = GL.GL_FLOAT if dtype == np.float32 else GL.GL_UNSIGNED_BYTE

    def make_current(self, context) -> None:
        if not osmesa.OSMesaMakeCurrent(context, self.pixels.ctypes.data_as(ctypes.c_void_p),
                                        self.gl_type, self.width, self.height):
            raise RuntimeError("OSMesaMakeCurrent failed")


def set_lighting(case: dict) -> None:
    """Load the case's lights, materials and light model into fixed-function state."""
    max_lights = int(GL.glGetIntegerv(GL.GL_MAX_LIGHTS))
    lights = case["lights"]
    if len(lights) > max_lights:
        raise ValueError(f"{len(lights)} lights, GL_MAX_LIGHTS is {max_lights}")
    GL.glEnable(GL.GL_LIGHTING)
    GL.glEnable(GL.GL_NORMALIZE)
    GL.glDisable(GL.GL_COLOR_MATERIAL)
    GL.glMatrixMode(GL.GL_MODELVIEW)
    GL.glLoadIdentity()  # light positions and directions are given in eye space
    for index in range(max_lights):
        light = GL.GL_LIGHT0 + index
        if index >= len(lights):
            GL.glDisable(light)
            continue
        spec = lights[index]
        GL.glEnable(light)
        for name, pname in (("ambient", GL.GL_AMBIENT), ("diffuse", GL.GL_DIFFUSE),
                            ("specular", GL.GL_SPECULAR), ("position", GL.GL_POSITION)):
            GL.glLightfv(light, pname, np.asarray(spec[name], dtype=np.float32))
        GL.glLightfv(light, GL.GL_SPOT_DIRECTION, np.asarray(spec["spot_direction"], dtype=np.float32))
        GL.glLightf(light, GL.GL_SPOT_EXPONENT, spec["spot_exponent"])
        GL.glLightf(light, GL.GL_SPOT_CUTOFF, spec["spot_cutoff"])
        constant, linear, quadratic = spec["attenuation"]
        GL.glLightf(light, GL.GL_CONSTANT_ATTENUATION, constant)
        GL.glLightf(light, GL.GL_LINEAR_ATTENUATION, linear)
        GL.glLightf(light, GL.GL_QUADRATIC_ATTENUATION, quadratic)

    for face, material in ((GL.GL_FRONT_AND_BACK, case["front"]), (GL.GL_BACK, case.get("back"))):
        if material is None:
            continue
        for name, pname in (("ambient", GL.GL_AMBIENT), ("diffuse", GL.GL_DIFFUSE),
                            ("specular", GL.GL_SPECULAR), ("emission", GL.GL_EMISSION)):
            GL.glMaterialfv(face, pname, np.asarray(material[name], dtype=np.float32))
        GL.glMaterialf(face, GL.GL_SHININESS, material["shininess"])

    GL.glLightModelfv(GL.GL_LIGHT_MODEL_AMBIENT, np.asarray(case["global_ambient"], dtype=np.float32))
    GL.glLightModeli(GL.GL_LIGHT_MODEL_LOCAL_VIEWER, int(bool(case["local_viewer"])))
    GL.glLightModeli(GL.GL_LIGHT_MODEL_TWO_SIDE, int(bool(case["two_side"])))
    GL.glLightModeli(GL.GL_LIGHT_MODEL_COLOR_CONTROL,
                     GL.GL_SEPARATE_SPECULAR_COLOR if case["separate_specular"] else GL.GL_SINGLE_COLOR)
    clamp = GL.GL_TRUE if case["clamp"] else GL.GL_FALSE
    GL.glClampColor(GL.GL_CLAMP_VERTEX_COLOR, clamp)
    GL.glClampColor(GL.GL_CLAMP_FRAGMENT_COLOR, clamp)
    GL.glClampColor(GL.GL_CLAMP_READ_COLOR, clamp)


def orthographic_projection() -> None:
    GL.glMatrixMode(GL.GL_PROJECTION)
    GL.glLoadIdentity()
    GL.glOrtho(-VIEW_EXTENT, VIEW_EXTENT, -VIEW_EXTENT, VIEW_EXTENT, -VIEW_EXTENT, VIEW_EXTENT)
    GL.glMatrixMode(GL.GL_MODELVIEW)


def feedback(case: dict, positions: np.ndarray, normals: np.ndarray) -> dict:
    """Lit vertex colours from glRenderMode(GL_FEEDBACK) with GL_3D_COLOR."""
    GL.glViewport(0, 0, FEEDBACK_VIEWPORT, FEEDBACK_VIEWPORT)
    orthographic_projection()
    primitive = {"points": GL.GL_POINTS, "triangles": GL.GL_TRIANGLES}[case["primitive"]]
    GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_FILL)
    GL.glDisable(GL.GL_CULL_FACE)
    GL.glFrontFace(GL.GL_CCW)
    # Room for every vertex plus one token (and a vertex count for polygons) per primitive.
    size = len(positions) * (FLOATS_PER_VERTEX + 2) + 16
    buffer = np.zeros(size, dtype=np.float32)
    raw_gl.glFeedbackBuffer(size, GL.GL_3D_COLOR, buffer.ctypes.data_as(ctypes.POINTER(ctypes.c_float)))
    raw_gl.glRenderMode(GL.GL_FEEDBACK)
    GL.glBegin(primitive)
    for position, normal in zip(positions, normals):
        GL.glNormal3dv(normal)
        GL.glVertex3dv(position)
    GL.glEnd()
    count = raw_gl.glRenderMode(GL.GL_RENDER)
    if count < 0:
        raise RuntimeError("feedback buffer overflow")
    records = parse_feedback(buffer[:count])
    if len(records) != len(positions):
        raise RuntimeError(f"feedback returned {len(records)} vertices for {len(positions)}: some were clipped")
    records = np.asarray(records, dtype=np.float64)
    return {"colors": records[:, 3:].tolist(), "window": records[:, :3].tolist()}


def parse_feedback(buffer: np.ndarray) -> list:
    """Vertex records (x, y, z, r, g, b, a) of the point and polygon tokens, in order."""
    vertices, index = [], 0
    while index < len(buffer):
        token = int(buffer[index])
        index += 1
        if token == GL.GL_POINT_TOKEN:
            count = 1
        elif token == GL.GL_POLYGON_TOKEN:
            count = int(buffer[index])
            index += 1
        else:
            raise RuntimeError(f"unexpected feedback token {token}")
        for _ in range(count):
            vertices.append(buffer[index:index + FLOATS_PER_VERTEX].tolist())
            index += FLOATS_PER_VERTEX
    return vertices


def pixels(case: dict, positions: np.ndarray, normals: np.ndarray, framebuffer: "Framebuffer") -> dict:
    """Fragment colours of 1-pixel points: the primary plus the secondary (colour sum)."""
    if case["primitive"] != "points":
        raise ValueError("pixels readback draws points only")
    width = framebuffer.width
    if len(positions) > width * framebuffer.height:
        raise ValueError("too many points for the framebuffer")
    GL.glViewport(0, 0, width, framebuffer.height)
    GL.glDisable(GL.GL_DITHER)
    GL.glDisable(GL.GL_DEPTH_TEST)
    GL.glDisable(GL.GL_POINT_SMOOTH)
    GL.glPointSize(1.0)
    GL.glClearColor(0.0, 0.0, 0.0, 0.0)
    GL.glClear(GL.GL_COLOR_BUFFER_BIT)
    targets = []
    for index, (position, normal) in enumerate(zip(positions, normals)):
        # A projection whose last column alone is non-zero sends every eye-space point to the
        # same clip position, the centre of pixel `index`; lighting happens in eye space, so it
        # does not see the projection.
        column, row = index % width, index // width
        x_ndc = 2 * (column + 0.5) / width - 1
        y_ndc = 2 * (row + 0.5) / framebuffer.height - 1
        projection = np.zeros((4, 4))
        projection[:, 3] = (x_ndc, y_ndc, 0.0, 1.0)
        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadMatrixd(projection.T.ravel())  # GL takes column-major
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glBegin(GL.GL_POINTS)
        GL.glNormal3dv(normal)
        GL.glVertex3dv(position)
        GL.glEnd()
        targets.append((row, column))
    GL.glFinish()
    image = np.empty((framebuffer.height, width, 4), dtype=np.float32)
    GL.glReadPixels(0, 0, width, framebuffer.height, GL.GL_RGBA, GL.GL_FLOAT,
                    image.ctypes.data_as(ctypes.c_void_p))
    colors = np.array([image[row, column] for row, column in targets], dtype=np.float64)
    return {"colors": colors.tolist(), "window": None}


PIXELS_SIZE = 32


def run(cases: list[dict]) -> dict:
    context = create_context()
    framebuffers = {"float": Framebuffer(PIXELS_SIZE, PIXELS_SIZE, np.float32),
                    "8-bit": Framebuffer(PIXELS_SIZE, PIXELS_SIZE, np.uint8)}
    framebuffers["float"].make_current(context)
    results = []
    for case in cases:
        positions = np.asarray(case["positions"], dtype=np.float64).reshape(-1, 3)
        normals = np.asarray(case["normals"], dtype=np.float64).reshape(-1, 3)
        framebuffer = framebuffers["8-bit" if case["readback"] == "pixels8" else "float"]
        framebuffer.make_current(context)
        set_lighting(case)
        if case["readback"] == "feedback":
            results.append(feedback(case, positions, normals))
        elif case["readback"] in ("pixels", "pixels8"):
            results.append(pixels(case, positions, normals, framebuffer))
        else:
            raise ValueError(f"unknown readback {case['readback']!r}")
        error = GL.glGetError()
        if error != GL.GL_NO_ERROR:
            raise RuntimeError(f"GL error {error:#x} in case {len(results) - 1}")
    info = {"version": GL.glGetString(GL.GL_VERSION).decode(),
            "renderer": GL.glGetString(GL.GL_RENDERER).decode(),
            "max_lights": int(GL.glGetIntegerv(GL.GL_MAX_LIGHTS)),
            "view_extent": VIEW_EXTENT, "feedback_viewport": FEEDBACK_VIEWPORT}
    osmesa.OSMesaDestroyContext(context)
    return {"results": results, "info": info}


def main() -> int:
    document = json.load(sys.stdin)
    json.dump(run(document["cases"]), sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
