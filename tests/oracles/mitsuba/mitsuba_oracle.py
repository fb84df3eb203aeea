"""Mitsuba 3 as an oracle: the same inei scene, built in Mitsuba and rendered there.

Conversions are small and explicit, one function per kind of part; anything inei has and
Mitsuba cannot express exactly raises :class:`Unsupported` rather than being approximated.

============================  =====================================================================
inei                          Mitsuba 3 (``llvm_ad_rgb`` by default)
============================  =====================================================================
Camera                        ``perspective``, ``fov_axis = "y"``, ``to_world = look_at``;
                              ``hdrfilm`` with a box filter (each sample counts in its own pixel,
                              as in inei), ``independent`` sampler unless
                              another is asked for
TriangleMesh                  a temporary binary PLY (positions, vertex normals), type ``ply``;
                              one shape per material of the mesh
diffuse (Lambert) material    ``diffuse`` with ``reflectance = diffuse``, in ``twosided``
emission on a mesh            ``area`` emitter, ``radiance = emission`` (front side only, as in
                              Mitsuba; see :data:`EMISSION_TWO_SIDED`)
mirror material               ``conductor`` with ``material = "none"``, scaled by ``mirror``
dielectric (transmission)     ``dielectric``, ``int_ior = ior``, ``ext_ior = 1``
glTF metal (metallic = 1)     ``principled`` with ``base_color``, ``metallic = 1``, ``roughness``
                              (GGX with visible-normal sampling, separable Smith, Schlick
                              Fresnel with F0 = base colour, α = max(ρ², 0.001)), in
                              ``twosided``; a dielectric base (metallic < 1) is Unsupported:
                              Mitsuba's base is Disney's diffuse with the exact Fresnel
subsurface material           ``dielectric`` boundary (``null`` when ior = 1) around an interior
                              ``homogeneous`` medium: ``albedo``, ``sigma_t = 1/mean_free_path``,
                              ``hg`` phase with ``g = anisotropy``; ``volpath`` integrator
uniform sky                   ``constant`` emitter, ``radiance``
environment map               ``envmap`` with ``filename``, ``scale = intensity`` and a
                              ``to_world`` for inei's ``rotation`` (see :func:`envmap_to_world`)
rect, disk, sphere lights     ``rectangle``, ``disk``, ``sphere`` shapes with an ``area``
                              emitter and a black BSDF (one-sided rects only)
============================  =====================================================================

Mitsuba's ``max_depth`` counts path *vertices*: 1 shows only emitters seen directly, 2 adds
direct lighting. :func:`mitsuba_max_depth` maps inei's setting onto it.
"""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DEFAULT_VARIANT = "llvm_ad_rgb"
LLVM_CANDIDATES = ("/usr/lib/x86_64-linux-gnu/libLLVM-19.so", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1",
                   "/usr/lib/aarch64-linux-gnu/libLLVM-19.so", "/usr/lib/aarch64-linux-gnu/libLLVM.so.19.1")

# Conventions of inei's path tracer that the conversion follows (inei/materials/bsdf.py, inei/lights/).
DIFFUSE_TWO_SIDED = True      # opaque components are two-sided: normals flip to the side of ω_o
EMISSION_TWO_SIDED = False    # emissive meshes emit from front (counter-clockwise) faces only


class Unsupported(ValueError):
    """The scene uses something Mitsuba cannot express exactly."""


def mitsuba(variant: str = DEFAULT_VARIANT):
    """Import Mitsuba with ``variant`` set; DrJit's LLVM backend is pointed at libLLVM 19.

    With only LLVM 15 present the LLVM variants abort the process at the first render, so the
    path is set before the first import when the variable is not already set.
    """
    if variant.startswith("llvm") and "DRJIT_LIBLLVM_PATH" not in os.environ:
        for candidate in LLVM_CANDIDATES:
            if Path(candidate).exists():
                os.environ["DRJIT_LIBLLVM_PATH"] = candidate
                break
    import mitsuba as mi

    mi.set_variant(variant)
    return mi


def mitsuba_max_depth(inei_max_depth: int) -> int:
    """Mitsuba's ``max_depth`` for inei's: both count path vertices after the camera (1 = emitters only)."""
    return int(inei_max_depth)


# --- parts -----------------------------------------------------------------------------------

def rgb(value) -> dict:
    return {"type": "rgb", "value": [float(c) for c in np.broadcast_to(np.asarray(value, float), (3,))]}


def sensor_dict(camera, spp: int, sampler: str = "independent") -> dict:
    """A perspective sensor with inei's camera: vertical fov, look-at frame, box-filtered film."""
    from mitsuba import ScalarTransform4f

    return {
        "type": "perspective",
        "fov_axis": "y",
        "fov": float(camera.fov),
        "near_clip": 1e-4,
        "far_clip": 1e6,
        "to_world": ScalarTransform4f().look_at(origin=list(camera.position), target=list(camera.look_at),
                                                up=list(camera.up)),
        "film": {"type": "hdrfilm", "width": camera.width, "height": camera.height,
                 "rfilter": {"type": "box"}, "pixel_format": "rgb", "component_format": "float32"},
        "sampler": {"type": sampler, "sample_count": int(spp)},
    }


def write_ply(path: Path, positions: np.ndarray, faces: np.ndarray, normals: np.ndarray | None,
              uvs: np.ndarray | None = None) -> Path:
    """A binary little-endian PLY with float32 positions (normals, texture coordinates) and int32
    triangles. ``uvs`` are inei's (v up); Mitsuba's bitmaps have v down, so the file holds 1 − v."""
    positions = np.asarray(positions, np.float32)
    columns = [positions] if normals is None else [positions, np.asarray(normals, np.float32)]
    if uvs is not None:
        uvs = np.asarray(uvs, np.float32)
        columns.append(np.stack([uvs[:, 0], 1.0 - uvs[:, 1]], axis=1))
    vertices = np.ascontiguousarray(np.concatenate(columns, axis=1))
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(positions)}",
              "property float x", "property float y", "property float z"]
    if normals is not None:
        header += ["property float nx", "property float ny", "property float nz"]
    if uvs is not None:
        header += ["property float u", "property float v"]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header"]
    face_records = np.zeros(len(faces), dtype=[("n", "u1"), ("v", "<i4", 3)])
    face_records["n"] = 3
    face_records["v"] = faces
    with open(path, "wb") as file:
        file.write(("\n".join(header) + "\n").encode("ascii"))
        file.write(vertices.astype("<f4").tobytes())
        file.write(face_records.tobytes())
    return path


def material_parts(material) -> dict:
    """``bsdf`` (and ``interior`` medium, ``emitter``) of a shape with an inei material."""
    parts: dict = {}
    diffuse, mirror, transmission = (np.asarray(getattr(material, k)) for k in ("diffuse", "mirror", "transmission"))
    if np.any(np.asarray(material.specular) > 0) and material.shininess > 0 and material.metallic_roughness is None:
        raise Unsupported(f"material {material.name!r}: Mitsuba 3 has no (normalised) Phong lobe")
    if material.metallic_roughness is not None:
        parts["bsdf"] = {"type": "twosided", "bsdf": metal_bsdf(material)}
    elif material.subsurface is not None:
        s = material.subsurface
        boundary = ({"type": "null"} if material.ior == 1.0 else
                    {"type": "dielectric", "int_ior": float(material.ior), "ext_ior": 1.0})
        parts["bsdf"] = boundary
        # Mitsuba's RGB textures hold values in [0, 1]: σ_t = scale × (σ_t / max σ_t)
        scale = float(np.max(s.sigma_t))
        parts["interior"] = {"type": "homogeneous", "albedo": rgb(s.albedo), "sigma_t": rgb(s.sigma_t / scale),
                             "scale": scale, "phase": {"type": "hg", "g": float(s.anisotropy)}}
    elif np.any(transmission > 0):
        if np.any(diffuse > 0) or np.any(mirror > 0):
            raise Unsupported(f"material {material.name!r}: glass mixed with diffuse or mirror")
        parts["bsdf"] = {"type": "dielectric", "int_ior": float(material.ior), "ext_ior": 1.0,
                         "specular_transmittance": rgb(transmission)}
    elif np.any(mirror > 0):
        if np.any(diffuse > 0):
            raise Unsupported(f"material {material.name!r}: mirror mixed with diffuse")
        parts["bsdf"] = {"type": "conductor", "material": "none", "specular_reflectance": rgb(mirror)}
    else:
        lambert = {"type": "diffuse", "reflectance": diffuse_reflectance(material)}
        parts["bsdf"] = {"type": "twosided", "bsdf": lambert} if DIFFUSE_TWO_SIDED else lambert
    if np.any(np.asarray(material.emission) > 0):
        if EMISSION_TWO_SIDED:
            raise Unsupported("Mitsuba's area emitter is one-sided")
        parts["emitter"] = {"type": "area", "radiance": rgb(material.emission)}
    return parts


MITSUBA_WRAP = {"repeat": "repeat", "mirrored_repeat": "mirror", "clamp_to_edge": "clamp"}
MITSUBA_FILTER = {"linear": "bilinear", "nearest": "nearest"}


def diffuse_reflectance(material) -> dict:
    """K_diff, or Mitsuba's ``bitmap`` for a diffuse texture over K_diff = 1 (the path tracer reads
    level 0 through the magnification filter, as Mitsuba's bitmap does)."""
    textures = material.textures
    if not textures:
        return rgb(material.diffuse)
    others = [slot for slot, _ in textures.items() if slot != "diffuse"]
    ref = textures.diffuse
    if others or ref is None:
        raise Unsupported(f"material {material.name!r}: only a diffuse texture is converted, not {others}")
    if not np.allclose(material.diffuse, 1.0) or ref.wrap_s != ref.wrap_t or not os.path.isfile(ref.path):
        raise Unsupported(f"material {material.name!r}: a bitmap needs K_diff = 1, one wrap mode and an image file")
    if ref.colour_space != "srgb":
        raise Unsupported(f"material {material.name!r}: a linear diffuse texture")
    return {"type": "bitmap", "filename": str(ref.path), "raw": False, "filter_type": MITSUBA_FILTER[ref.mag_filter],
            "wrap_mode": MITSUBA_WRAP[ref.wrap_s]}


def metal_bsdf(material) -> dict:
    """Mitsuba's ``principled`` BSDF for a glTF metal (inei's GGX BRDF with metallic = 1)."""
    description = material.metallic_roughness
    if description.metallic != 1.0:
        raise Unsupported(f"material {material.name!r}: Mitsuba's principled base is Disney's diffuse, not glTF's")
    if description.textures:
        raise Unsupported(f"material {material.name!r}: textures are not converted")
    return {"type": "principled", "base_color": rgb(description.base_color), "metallic": 1.0,
            "roughness": float(description.roughness)}


def mesh_shapes(mesh, folder: Path, stem: str) -> dict:
    """One ``ply`` shape per material of ``mesh``, keyed ``{stem}_{material index}``."""
    shapes = {}
    normals = mesh.normals if mesh.normals is not None else mesh.vertex_normals()
    for index, material in enumerate(mesh.materials):
        faces = mesh.faces[mesh.face_materials == index]
        if len(faces) == 0:
            continue
        used, remapped = np.unique(faces, return_inverse=True)
        uvs = mesh.uvs[used] if mesh.uvs is not None and material.textures else None
        path = write_ply(folder / f"{stem}_{index}.ply", mesh.positions[used], remapped.reshape(-1, 3),
                         normals[used], uvs)
        shapes[f"{stem}_{index}"] = {"type": "ply", "filename": str(path), "face_normals": False,
                                     **material_parts(material)}
    return shapes


def envmap_to_world(rotation_degrees: float = 0.0):
    """Mitsuba's ``to_world`` for an inei environment map turned by ``rotation`` about +y.

    Both look a direction d up in the map's frame at u = atan2(d_x, −d_z) / 2π,
    v = acos(d_y) / π (y up, u = 0 toward −z), texel centres at u = (i + ½)/W, v = j/(H − 1),
    bilinearly interpolated; inei then turns the map by ``rotation`` degrees about +y, the
    right-handed rotation Mitsuba's ``rotate`` builds.
    """
    from mitsuba import ScalarTransform4f

    return ScalarTransform4f().rotate(axis=[0.0, 1.0, 0.0], angle=float(rotation_degrees))


BLACK = {"type": "diffuse", "reflectance": rgb(0.0)}  # inei's analytic lights absorb, never reflect


def emitter_dict(emitter) -> dict:
    """A Mitsuba emitter (or emissive shape) for one of inei's path-tracer emitters."""
    from mitsuba import ScalarTransform4f

    from inei import lights as inei_emitters

    if isinstance(emitter, inei_emitters.UniformSky):
        return {"type": "constant", "radiance": rgb(emitter.radiance)}
    if isinstance(emitter, inei_emitters.EnvironmentMap):
        return {"type": "envmap", "filename": str(emitter.path), "scale": float(emitter.intensity),
                "to_world": envmap_to_world(emitter.rotation)}
    if isinstance(emitter, inei_emitters.RectLight):
        if emitter.two_sided:
            raise Unsupported("Mitsuba's area emitter is one-sided")
        u, v = inei_emitters.rect_axes(emitter.normal)
        matrix = np.eye(4)
        matrix[:3, 0], matrix[:3, 1] = u * emitter.size[0] / 2, v * emitter.size[1] / 2
        matrix[:3, 2], matrix[:3, 3] = emitter.normal, emitter.position
        return {"type": "rectangle", "to_world": ScalarTransform4f(matrix.tolist()), "bsdf": BLACK,
                "emitter": {"type": "area", "radiance": rgb(emitter.radiance)}}
    if isinstance(emitter, inei_emitters.DiskLight):
        u, v = inei_emitters.rect_axes(emitter.normal)
        matrix = np.eye(4)
        matrix[:3, 0], matrix[:3, 1] = u * emitter.radius, v * emitter.radius
        matrix[:3, 2], matrix[:3, 3] = emitter.normal, emitter.position
        return {"type": "disk", "to_world": ScalarTransform4f(matrix.tolist()), "bsdf": BLACK,
                "emitter": {"type": "area", "radiance": rgb(emitter.radiance)}}
    if isinstance(emitter, inei_emitters.SphereLight):
        return {"type": "sphere", "center": list(emitter.position), "radius": float(emitter.radius),
                "bsdf": BLACK, "emitter": {"type": "area", "radiance": rgb(emitter.radiance)}}
    raise Unsupported(f"no exact Mitsuba equivalent of {type(emitter).__name__}")


@dataclass
class MitsubaScene:
    """A loaded Mitsuba scene and the settings it was built with."""

    scene: object
    variant: str
    width: int
    height: int

    def render(self, spp: int, seed: int = 0) -> np.ndarray:
        """One (H, W, 3) float64 image, ``spp`` samples per pixel."""
        mi = mitsuba(self.variant)
        return np.asarray(mi.render(self.scene, spp=int(spp), seed=int(seed)), dtype=np.float64)[..., :3]

    def passes(self, count: int, spp: int, first_seed: int = 0) -> np.ndarray:
        """``(count, H, W, 3)`` independent renders with seeds first_seed, first_seed + 1, ..."""
        return np.stack([self.render(spp, first_seed + k) for k in range(count)])


def scene_dict(scene, *, folder: Path, spp: int = 16, max_depth: int | None = None,
               integrator: str | None = None, sampler: str = "independent") -> dict:
    """The Mitsuba scene dict of an inei :class:`~inei.scene.build.Scene`.

    ``integrator`` is ``"path"`` or ``"volpath"`` (``None``: ``volpath`` when a material has a
    subsurface medium). ``max_depth`` is inei's (``None``: the scene's render setting).
    """
    if scene.lights:
        raise Unsupported("point, spot and directional lights are not converted")
    depth = scene.settings.max_depth if max_depth is None else max_depth
    has_medium = any(m.subsurface is not None for o in scene.objects for m in o.mesh.materials)
    kind = integrator or ("volpath" if has_medium else "path")
    result = {"type": "scene",
              "integrator": {"type": kind, "max_depth": mitsuba_max_depth(depth)},
              "sensor": sensor_dict(scene.camera, spp, sampler)}
    for index, obj in enumerate(scene.objects):
        result.update(mesh_shapes(obj.mesh, folder, f"object{index}"))
    for index, emitter in enumerate(scene.emitters):
        result[f"emitter{index}"] = emitter_dict(emitter)
    background = np.asarray(scene.settings.background, float)
    if np.any(background > 0) and not scene.emitters:
        result["background"] = {"type": "constant", "radiance": rgb(background)}
    return result


def load(scene, *, variant: str = DEFAULT_VARIANT, spp: int = 16, max_depth: int | None = None,
         integrator: str | None = None, sampler: str = "independent") -> MitsubaScene:
    """Build ``scene`` in Mitsuba (the temporary PLY files are gone once it is loaded)."""
    mi = mitsuba(variant)
    with tempfile.TemporaryDirectory(prefix="inei-mitsuba-") as folder:
        loaded = mi.load_dict(scene_dict(scene, folder=Path(folder), spp=spp, max_depth=max_depth,
                                         integrator=integrator, sampler=sampler))
    return MitsubaScene(loaded, variant, scene.camera.width, scene.camera.height)
