"""The benchmark's peer: Mesa llvmpipe running a GLSL Blinn-Phong fragment shader via moderngl.

The fragment shader is the lecture's equation with per-pixel interpolated normals, point
lights only (the benchmark's scene), no clamping, no spot factor (C_spot = 1):

    I_tot = L_glob ⊗ K_amb + L_emi
          + Σ_k { K_amb ⊗ L_amb^k + d^k ( max(N·L, 0) K_diff ⊗ L_diff^k + max(N·H, 0)^K_shi K_spec ⊗ L_spec^k ) }
    d^k = 1 / (s_c + s_l r + s_q r²),   H = (L + V) / |L + V|,   V = (eye − P) / |eye − P|

which is ``inei.shading.shade(..., specular="blinn", convention="lecture")``, so the images
can be compared pixel by pixel. Shading happens in world space, in float32, into an RGBA32F
framebuffer (linear, unclamped). The light count is a compile-time constant, so llvmpipe
unrolls the light loop; back faces are culled and the depth test is on, as any GL program
drawing a closed mesh would.

The context is ``moderngl.create_standalone_context(backend="egl")`` (EGL surfaceless), forced
onto Mesa's llvmpipe: the module sets ``LIBGL_ALWAYS_SOFTWARE=1``, ``GALLIUM_DRIVER=llvmpipe``
and, where Mesa's glvnd vendor file exists, ``__EGL_VENDOR_LIBRARY_FILENAMES`` to it (so a GPU
driver is never picked), unless they are set already, and refuses any other renderer.
llvmpipe uses every core unless ``LP_NUM_THREADS`` says otherwise.

Run it to time the benchmark scene: ``python bench/peers/moderngl_blinn.py [--frames N]``.

Interface for ``bench/bench_local.py``::

    scene = benchmark_scene()                 # 1024², ~100k-triangle UV sphere, 8 point lights
    peer = ModernglBlinnRenderer(scene.positions, scene.normals, scene.faces,
                                 scene.camera_matrices, scene.lights, scene.material,
                                 global_ambient=scene.global_ambient)
    image = peer.render()                     # (H, W, 3) float32, row 0 at the top
    times = time_frames(peer)                 # median draw+finish and readback, ms
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple, Sequence

import numpy as np

from inei import Material, PointLight
from inei.camera import Camera

# --- the benchmark scene (issue 2) ----------------------------------------------------------

BENCH_RESOLUTION = 1024
BENCH_TRIANGLES = 100_000
BENCH_LIGHTS = 8
SPHERE_RADIUS = 1.0
# Camera distance and field of view: the sphere's silhouette spans 97% of the frame height.
CAMERA_DISTANCE = 3.0
CAMERA_FOV_DEGREES = 40.0
# Lights sit on a ring in front of the sphere, this far from its centre.
LIGHT_RING_RADIUS = 2.5
LIGHT_ATTENUATION = (1.0, 0.1, 0.05)
BENCH_MATERIAL = Material(ambient=(0.2, 0.2, 0.2), diffuse=(0.7, 0.55, 0.4),
                          specular=(0.6, 0.6, 0.6), shininess=32.0, emission=(0.02, 0.02, 0.02))
BENCH_GLOBAL_AMBIENT = (0.05, 0.05, 0.05)
WARMUP_FRAMES = 3
TIMED_FRAMES = 20

MESA_EGL_VENDOR = Path("/usr/share/glvnd/egl_vendor.d/50_mesa.json")
SOFTWARE_RENDERER = "llvmpipe"


class CameraMatrices(NamedTuple):
    """World-to-eye ``view`` and eye-to-clip ``projection`` (4×4, row-major, column vectors)
    and the image size in pixels."""

    view: np.ndarray
    projection: np.ndarray
    width: int
    height: int

    @property
    def eye(self) -> np.ndarray:
        """The camera position in world space."""
        return np.linalg.inv(self.view)[:3, 3]


def perspective(fov_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL's perspective projection (gluPerspective), vertical field of view in degrees."""
    f = 1.0 / math.tan(math.radians(fov_degrees) / 2.0)
    return np.array([[f / aspect, 0.0, 0.0, 0.0],
                     [0.0, f, 0.0, 0.0],
                     [0.0, 0.0, (far + near) / (near - far), 2.0 * far * near / (near - far)],
                     [0.0, 0.0, -1.0, 0.0]])


def camera_matrices(camera: Camera, near: float, far: float) -> CameraMatrices:
    """The GL matrices of an inei camera: pixel (x, y)'s centre sees what inei's ray does."""
    return CameraMatrices(camera.view_matrix(), perspective(camera.fov, camera.aspect, near, far),
                          camera.width, camera.height)


def uv_sphere(radius: float, segments: int, rings: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A UV sphere at the origin, poles on y: positions (V, 3), unit normals (V, 3), faces (F, 3).

    ``2 segments (rings − 1)`` counter-clockwise triangles seen from outside.
    """
    theta = np.pi * np.arange(1, rings) / rings
    phi = 2.0 * np.pi * np.arange(segments) / segments
    ring = np.stack([np.sin(theta)[:, None] * np.sin(phi), np.cos(theta)[:, None] * np.ones_like(phi),
                     np.sin(theta)[:, None] * np.cos(phi)], axis=-1).reshape(-1, 3)
    normals = np.concatenate([[[0.0, 1.0, 0.0]], ring, [[0.0, -1.0, 0.0]]])
    south = len(normals) - 1
    j = np.arange(segments)

    def vertex(band, segment):
        return 1 + band * segments + segment % segments

    faces = [np.stack([np.zeros(segments, int), vertex(0, j), vertex(0, j + 1)], axis=1)]
    for band in range(rings - 2):
        a, b, c, d = vertex(band, j), vertex(band, j + 1), vertex(band + 1, j), vertex(band + 1, j + 1)
        faces += [np.stack([a, c, d], axis=1), np.stack([a, d, b], axis=1)]
    faces.append(np.stack([np.full(segments, south), vertex(rings - 2, j + 1), vertex(rings - 2, j)], axis=1))
    return radius * normals, normals, np.concatenate(faces).astype(np.int32)


def sphere_resolution(triangles: int) -> tuple[int, int]:
    """Segments and rings (segments = rings) whose UV sphere has about ``triangles`` faces."""
    rings = max(3, round((1.0 + math.sqrt(1.0 + 2.0 * triangles)) / 2.0))
    return rings, rings


def ring_lights(count: int, *, radius: float = LIGHT_RING_RADIUS,
                attenuation=LIGHT_ATTENUATION) -> list[PointLight]:
    """``count`` coloured point lights on a tilted ring in front of the sphere."""
    lights = []
    for k in range(count):
        angle = 2.0 * math.pi * k / count
        position = (radius * math.cos(angle), radius * math.sin(angle) * 0.8, 1.2 + 0.6 * math.sin(2 * angle))
        hue = np.array([math.cos(angle), math.cos(angle - 2.1), math.cos(angle + 2.1)]) * 0.5 + 0.5
        colour = tuple(float(c) for c in (0.25 + 0.75 * hue) * 2.0 / max(count, 1) ** 0.5)
        lights.append(PointLight(position=position, attenuation=attenuation, ambient=(0.01, 0.01, 0.01),
                                 diffuse=colour, specular=colour))
    return lights


@dataclass
class BenchScene:
    """Everything both renderers need, in world space."""

    positions: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    camera: Camera
    camera_matrices: CameraMatrices
    lights: list
    material: Material
    global_ambient: tuple = BENCH_GLOBAL_AMBIENT
    background: tuple = (0.0, 0.0, 0.0)

    @property
    def triangle_count(self) -> int:
        return len(self.faces)


def benchmark_scene(triangles: int = BENCH_TRIANGLES, resolution: int = BENCH_RESOLUTION,
                    light_count: int = BENCH_LIGHTS, *, width: int | None = None,
                    height: int | None = None) -> BenchScene:
    """Issue 2's scene: a UV sphere of about ``triangles`` faces filling most of the frame,
    ``light_count`` attenuated point lights. ``resolution`` is the square image size."""
    segments, rings = sphere_resolution(triangles)
    positions, normals, faces = uv_sphere(SPHERE_RADIUS, segments, rings)
    width, height = width or resolution, height or resolution
    camera = Camera(position=(0.0, 0.0, CAMERA_DISTANCE), look_at=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0),
                    fov=CAMERA_FOV_DEGREES, width=width, height=height)
    near, far = CAMERA_DISTANCE - 1.5 * SPHERE_RADIUS, CAMERA_DISTANCE + 1.5 * SPHERE_RADIUS
    return BenchScene(positions, normals, faces, camera, camera_matrices(camera, near, far),
                      ring_lights(light_count), BENCH_MATERIAL)


# --- the renderer ------------------------------------------------------------------------

VERTEX_SHADER = """
#version 330
uniform mat4 view_projection;  // world -> clip
in vec3 in_position;
in vec3 in_normal;
out vec3 v_position;           // world space
out vec3 v_normal;
void main() {
    v_position = in_position;
    v_normal = in_normal;
    gl_Position = view_projection * vec4(in_position, 1.0);
}
"""

# NUM_LIGHTS and SHININESS_IS_ZERO are #defined in front of this.
BLINN_PHONG_FRAGMENT_SHADER = """
uniform vec3 eye;
uniform vec3 global_ambient;    // L_glob
uniform vec3 K_amb;
uniform vec3 K_diff;
uniform vec3 K_spec;
uniform float K_shi;
uniform vec3 L_emi;
uniform vec3 light_position[NUM_LIGHTS];
uniform vec3 L_amb[NUM_LIGHTS];
uniform vec3 L_diff[NUM_LIGHTS];
uniform vec3 L_spec[NUM_LIGHTS];
uniform vec3 attenuation[NUM_LIGHTS];  // (s_c, s_l, s_q)
in vec3 v_position;
in vec3 v_normal;
out vec4 colour;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(eye - v_position);
    vec3 I_tot = global_ambient * K_amb + L_emi;
    for (int k = 0; k < NUM_LIGHTS; ++k) {
        vec3 to_light = light_position[k] - v_position;
        float r = length(to_light);
        vec3 L = to_light / r;
        vec3 H = normalize(L + V);
        float d = 1.0 / (attenuation[k].x + attenuation[k].y * r + attenuation[k].z * r * r);
        float N_dot_L = max(dot(N, L), 0.0);
#if SHININESS_IS_ZERO
        float specular_factor = 1.0;  // max(N·H, 0)^0 = 1
#else
        float specular_factor = pow(max(dot(N, H), 0.0), K_shi);
#endif
        vec3 I_amb = K_amb * L_amb[k];
        vec3 I_diff = N_dot_L * K_diff * L_diff[k];
        vec3 I_spec = specular_factor * K_spec * L_spec[k];
        I_tot += I_amb + d * (I_diff + I_spec);
    }
    colour = vec4(I_tot, 1.0);
}
"""

# Same inputs, writing the interpolated world position and unit normal (for checking).
GEOMETRY_FRAGMENT_SHADER = """
#version 330
in vec3 v_position;
in vec3 v_normal;
layout(location = 0) out vec4 position;
layout(location = 1) out vec4 normal;
void main() {
    position = vec4(v_position, 1.0);
    normal = vec4(normalize(v_normal), 1.0);
}
"""


def prefer_llvmpipe() -> None:
    """Point Mesa's EGL at llvmpipe before the first context is made (keeps settings already set)."""
    os.environ.setdefault("LIBGL_ALWAYS_SOFTWARE", "1")
    os.environ.setdefault("GALLIUM_DRIVER", SOFTWARE_RENDERER)
    if MESA_EGL_VENDOR.exists():
        os.environ.setdefault("__EGL_VENDOR_LIBRARY_FILENAMES", str(MESA_EGL_VENDOR))


def create_llvmpipe_context():
    """A standalone EGL (surfaceless) moderngl context on Mesa llvmpipe."""
    import moderngl  # optional dependency: only the benchmark needs it

    prefer_llvmpipe()
    context = moderngl.create_standalone_context(backend="egl")
    renderer = context.info["GL_RENDERER"]
    if SOFTWARE_RENDERER not in renderer:
        context.release()
        raise RuntimeError(f"expected Mesa {SOFTWARE_RENDERER}, got the GL renderer {renderer!r}")
    return context


def _float32(values) -> bytes:
    return np.ascontiguousarray(values, dtype=np.float32).tobytes()


class ModernglBlinnRenderer:
    """Draw an indexed triangle mesh with the Blinn-Phong fragment shader on llvmpipe.

    Parameters
    ----------
    positions : (V, 3) float
        World-space vertex positions.
    normals : (V, 3) float
        Vertex normals, interpolated and normalised per pixel.
    faces : (F, 3) int
        Counter-clockwise triangles (seen from outside); back faces are culled.
    camera_matrices : CameraMatrices
        View and projection matrices and the image size.
    lights : sequence of PointLight
        At least one point light.
    material : Material
        K_amb, K_diff, K_spec, K_shi and L_emi.
    global_ambient : (3,) float
        L_glob.
    background : (3,) float
        Colour of pixels that see no surface.
    """

    def __init__(self, positions, normals, faces, camera_matrices: CameraMatrices,
                 lights: Sequence[PointLight], material: Material, *,
                 global_ambient=BENCH_GLOBAL_AMBIENT, background=(0.0, 0.0, 0.0), context=None):
        import moderngl

        if not lights:
            raise ValueError("the peer shader needs at least one light")
        if not all(isinstance(light, PointLight) for light in lights):
            raise ValueError("the peer shader implements point lights only (the benchmark's scene)")
        self.ctx = context or create_llvmpipe_context()
        self.width, self.height = int(camera_matrices.width), int(camera_matrices.height)
        self.background = tuple(float(c) for c in background)
        header = (f"#version 330\n#define NUM_LIGHTS {len(lights)}\n"
                  f"#define SHININESS_IS_ZERO {int(material.shininess == 0.0)}\n")
        self.program = self.ctx.program(vertex_shader=VERTEX_SHADER,
                                        fragment_shader=header + BLINN_PHONG_FRAGMENT_SHADER)
        self.geometry_program = self.ctx.program(vertex_shader=VERTEX_SHADER,
                                                 fragment_shader=GEOMETRY_FRAGMENT_SHADER)
        vertices = np.hstack([np.asarray(positions, np.float32).reshape(-1, 3),
                              np.asarray(normals, np.float32).reshape(-1, 3)])
        self.vertex_buffer = self.ctx.buffer(vertices.tobytes())
        self.index_buffer = self.ctx.buffer(np.ascontiguousarray(faces, dtype=np.uint32).tobytes())
        self.vertex_arrays = [
            self.ctx.vertex_array(program, [(self.vertex_buffer, "3f 3f", "in_position", "in_normal")],
                                  index_buffer=self.index_buffer, index_element_size=4)
            for program in (self.program, self.geometry_program)]
        size = (self.width, self.height)
        self.depth = self.ctx.depth_renderbuffer(size)
        self.colour = self.ctx.texture(size, 4, dtype="f4")
        self.framebuffer = self.ctx.framebuffer(color_attachments=[self.colour], depth_attachment=self.depth)
        self.geometry_targets = [self.ctx.texture(size, 4, dtype="f4") for _ in range(2)]
        self.geometry_framebuffer = self.ctx.framebuffer(color_attachments=self.geometry_targets,
                                                         depth_attachment=self.depth)
        self.moderngl = moderngl
        self.set_camera(camera_matrices)
        self.set_lighting(lights, material, global_ambient)

    def set_camera(self, camera_matrices: CameraMatrices) -> None:
        view_projection = np.asarray(camera_matrices.projection) @ np.asarray(camera_matrices.view)
        for program in (self.program, self.geometry_program):
            program["view_projection"].write(_float32(view_projection.T))  # GL is column-major
        self.program["eye"].value = tuple(float(c) for c in camera_matrices.eye)

    def set_lighting(self, lights: Sequence[PointLight], material: Material, global_ambient) -> None:
        """Upload lights and material (the light count is fixed at construction)."""
        uniforms = {
            "global_ambient": global_ambient, "K_amb": material.ambient, "K_diff": material.diffuse,
            "K_spec": material.specular, "L_emi": material.emission,
            "light_position": [light.position for light in lights],
            "L_amb": [light.ambient for light in lights], "L_diff": [light.diffuse for light in lights],
            "L_spec": [light.specular for light in lights],
            "attenuation": [light.attenuation for light in lights],
        }
        for name, value in uniforms.items():
            if name in self.program:  # the compiler drops uniforms that do not reach the output
                self.program[name].write(_float32(value))
        if "K_shi" in self.program:
            self.program["K_shi"].value = float(material.shininess)

    def _prepare(self, framebuffer) -> None:
        framebuffer.use()
        self.ctx.enable(self.moderngl.DEPTH_TEST | self.moderngl.CULL_FACE)
        self.ctx.front_face = "ccw"
        self.ctx.cull_face = "back"

    def draw(self) -> None:
        """Clear, draw the mesh and wait for llvmpipe to finish (``glFinish``)."""
        self._prepare(self.framebuffer)
        self.framebuffer.clear(*self.background, 1.0, depth=1.0)
        self.vertex_arrays[0].render(self.moderngl.TRIANGLES)
        self.ctx.finish()

    def read(self) -> np.ndarray:
        """The colour buffer as (H, W, 3) float32, row 0 at the top."""
        data = self.framebuffer.read(components=3, dtype="f4")
        return np.frombuffer(data, dtype=np.float32).reshape(self.height, self.width, 3)[::-1].copy()

    def render(self) -> np.ndarray:
        """One frame: draw, finish and read back; (H, W, 3) float32 linear RGB."""
        self.draw()
        return self.read()

    def render_geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World position (H, W, 3), unit normal (H, W, 3) and coverage mask (H, W) per pixel."""
        self._prepare(self.geometry_framebuffer)
        self.geometry_framebuffer.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self.vertex_arrays[1].render(self.moderngl.TRIANGLES)
        self.ctx.finish()
        images = []
        for attachment in range(2):
            data = self.geometry_framebuffer.read(components=4, dtype="f4", attachment=attachment)
            images.append(np.frombuffer(data, dtype=np.float32).reshape(self.height, self.width, 4)[::-1])
        position, normal = images
        return position[..., :3].copy(), normal[..., :3].copy(), position[..., 3] > 0.5

    def release(self) -> None:
        self.ctx.release()


# --- timing ------------------------------------------------------------------------------

@dataclass
class FrameTimes:
    """Per-frame times in milliseconds, warm-up frames excluded.

    Wall times are what a user waits; ``draw_cpu_ms`` is the CPU time of the whole process
    (every llvmpipe thread) per draw, which other load on the machine disturbs much less.
    """

    draw_ms: list = field(default_factory=list)      # clear + draw + glFinish, wall
    readback_ms: list = field(default_factory=list)  # framebuffer to (H, W, 3) float32, wall
    draw_cpu_ms: list = field(default_factory=list)  # clear + draw + glFinish, CPU of all threads
    first_frame_ms: float = 0.0                      # the first draw: llvmpipe compiles shader variants

    @property
    def median_draw_ms(self) -> float:
        return statistics.median(self.draw_ms)

    @property
    def best_draw_ms(self) -> float:
        return min(self.draw_ms)

    @property
    def median_draw_cpu_ms(self) -> float:
        return statistics.median(self.draw_cpu_ms)

    @property
    def median_readback_ms(self) -> float:
        return statistics.median(self.readback_ms)

    @property
    def median_frame_ms(self) -> float:
        return statistics.median(d + r for d, r in zip(self.draw_ms, self.readback_ms))


def time_frames(renderer: ModernglBlinnRenderer, frames: int = TIMED_FRAMES,
                warmup: int = WARMUP_FRAMES) -> FrameTimes:
    """Median draw (+ glFinish) and readback times over ``frames`` frames after ``warmup``."""
    times = FrameTimes()
    start = time.perf_counter()
    renderer.draw()
    times.first_frame_ms = (time.perf_counter() - start) * 1e3
    renderer.read()
    for _ in range(max(warmup - 1, 0)):
        renderer.render()
    for _ in range(frames):
        start, start_cpu = time.perf_counter(), time.process_time()
        renderer.draw()
        drawn, drawn_cpu = time.perf_counter(), time.process_time()
        renderer.read()
        times.draw_ms.append((drawn - start) * 1e3)
        times.draw_cpu_ms.append((drawn_cpu - start_cpu) * 1e3)
        times.readback_ms.append((time.perf_counter() - drawn) * 1e3)
    return times


def peer_for(scene: BenchScene, context=None) -> ModernglBlinnRenderer:
    """The peer renderer set up for a :class:`BenchScene`."""
    return ModernglBlinnRenderer(scene.positions, scene.normals, scene.faces, scene.camera_matrices,
                                 scene.lights, scene.material, global_ambient=scene.global_ambient,
                                 background=scene.background, context=context)


def reference_error(peer: ModernglBlinnRenderer, scene: BenchScene) -> float:
    """Largest |peer − inei| over covered pixels, inei shading the peer's own interpolated
    positions and normals with ``shade(..., specular="blinn", convention="lecture")``."""
    from inei.shading import shade

    image = peer.render()
    position, normal, mask = peer.render_geometry()
    expected = shade(position[mask], normal[mask], scene.camera_matrices.eye, scene.material,
                     scene.lights, specular="blinn", convention="lecture",
                     global_ambient=scene.global_ambient)
    return float(np.max(np.abs(image[mask] - expected)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=TIMED_FRAMES)
    parser.add_argument("--warmup", type=int, default=WARMUP_FRAMES)
    parser.add_argument("--triangles", type=int, default=BENCH_TRIANGLES)
    parser.add_argument("--resolution", type=int, default=BENCH_RESOLUTION)
    parser.add_argument("--lights", type=int, default=BENCH_LIGHTS)
    parser.add_argument("--check", action="store_true",
                        help="also compare the image with inei's reference shading")
    arguments = parser.parse_args(argv)
    scene = benchmark_scene(arguments.triangles, arguments.resolution, arguments.lights)
    start = time.perf_counter()
    peer = peer_for(scene)
    setup_ms = (time.perf_counter() - start) * 1e3
    times = time_frames(peer, arguments.frames, arguments.warmup)
    coverage = peer.render_geometry()[2].mean()
    print(f"renderer  {peer.ctx.info['GL_RENDERER']} ({peer.ctx.info['GL_VERSION']}), "
          f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', 'all')} of {os.cpu_count()} CPUs, "
          f"{platform.processor() or platform.machine()}")
    print(f"scene     {scene.camera.width}x{scene.camera.height}, {scene.triangle_count} triangles, "
          f"{len(scene.lights)} point lights, sphere covers {coverage:.0%} of the pixels")
    print(f"setup     {setup_ms:.1f} ms (context, shaders, buffers)   first frame {times.first_frame_ms:.1f} ms")
    print(f"draw      {times.median_draw_ms:.1f} ms/frame (median of {arguments.frames}, best "
          f"{times.best_draw_ms:.1f}; clear + draw + glFinish), CPU {times.median_draw_cpu_ms:.1f} ms/frame "
          f"over all threads")
    print(f"readback  {times.median_readback_ms:.1f} ms/frame (RGB float32)")
    print(f"total     {times.median_frame_ms:.1f} ms/frame")
    if arguments.check:
        print(f"check     max |peer - inei.shading.shade| = {reference_error(peer, scene):.2e}")
    peer.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
