"""Explain a pixel: the lecture's equation with this pixel's numbers substituted.

The explanation is computed with the readable reference functions of
:mod:`inei.shading.reference` on the renderer's own G-buffer, and its total is checked
against the rendered (kernel) pixel.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .integrators.local import LocalRenderer
from .shading.kernels import material_table
from .lights import DirectionalLight, PointLight, SpotLight
from .shading.reference import terms as reference_terms


@dataclass
class Evaluation:
    """One evaluation of the equation (a sample, a flat face, or a Gouraud corner)."""

    label: str
    weight: float
    point: np.ndarray
    material_name: str
    back_facing: bool
    terms: object  # ShadingTerms for one point
    texels: dict = field(default_factory=dict)  # slot -> RGBA texel read at this point
    uv: object = None                           # (s, t) where the texels were read
    textured: dict = field(default_factory=dict)  # the material's values with the texels applied

    @property
    def total(self) -> np.ndarray:
        return self.terms.total()[0]


@dataclass
class PixelExplanation:
    x: int
    y: int
    mode: str
    convention: str
    specular: str
    evaluations: list = field(default_factory=list)
    background_weight: float = 0.0
    background: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rendered: np.ndarray = field(default_factory=lambda: np.zeros(3))
    light_names: list = field(default_factory=list)

    @property
    def total(self) -> np.ndarray:
        total = self.background_weight * np.asarray(self.background, dtype=np.float64)
        for evaluation in self.evaluations:
            total = total + evaluation.weight * evaluation.total
        return total

    def text(self) -> str:
        return "\n".join(_format(self))


def _v(vector) -> str:
    return "(" + ", ".join(f"{c:.6g}" for c in np.asarray(vector).ravel()) + ")"


def _light_name(k: int, light) -> str:
    kind = {DirectionalLight: "directional", PointLight: "point", SpotLight: "spot"}[type(light)]
    return f"light {k} ({kind})"


def _format(e: PixelExplanation):
    yield f"pixel ({e.x}, {e.y}): {e.mode} shading, {e.convention} convention, {e.specular} specular"
    if e.convention == "lecture":
        yield "I_tot = L_glob ⊗ K_amb + L_emi + Σ_k C_spot^k { I_amb^k + d^k (I_diff^k + I_spec^k) }"
    else:
        yield "I_tot = L_emi + L_glob ⊗ K_amb + Σ_k d^k C_spot^k (I_amb^k + I_diff^k + f^k I_spec^k), clamped"
    for ev in e.evaluations:
        t = ev.terms
        yield ""
        yield f"{ev.label} (weight {ev.weight:.6g}): material {ev.material_name!r}" + (" [back face]" if ev.back_facing else "")
        yield f"  P = {_v(ev.point)}"
        if ev.texels:
            yield f"  texture coordinates (s, t) = {_v(ev.uv)}"
            for slot, texel in ev.texels.items():
                yield f"    {slot} texel (linear RGBA) = {_v(texel)}"
            yield (f"    K_amb = {_v(ev.textured['ambient'])}   K_diff = "
                   f"{_v(ev.textured['diffuse'])}   K_spec = {_v(ev.textured['specular'])}"
                   f"   K_shi = {ev.textured['shininess']:.6g}   L_emi = "
                   f"{_v(ev.textured['emission'])}  (textured)")
        yield f"  N = {_v(t.normal[0])}   V = {_v(t.to_eye[0])}"
        yield f"  L_emi = {_v(t.emission[0])}"
        yield f"  L_glob ⊗ K_amb = {_v(t.global_ambient[0])}"
        for k, light in enumerate(t.lights):
            yield f"  {e.light_names[k]}:"
            yield f"    L = {_v(light.to_light[0])}   r = {light.distance[0]:.6g}"
            yield f"    R = 2(L·N)N − L = {_v(light.reflected[0])}   H = (L+V)/|L+V| = {_v(light.half[0])}"
            yield (f"    N·L = {light.N_dot_L[0]:.6g}   R·V = {light.R_dot_V[0]:.6g}   "
                   f"N·H = {light.N_dot_H[0]:.6g}")
            yield f"    d = 1/(s_c + s_l r + s_q r²) = {light.attenuation[0]:.6g}   C_spot = {light.spot[0]:.6g}"
            yield f"    I_amb = K_amb ⊗ L_amb = {_v(light.ambient[0])}"
            yield f"    I_diff = max(N·L, 0) K_diff ⊗ L_diff = {_v(light.diffuse[0])}"
            cosine = "R·V" if e.specular == "phong" else "N·H"
            yield f"    I_spec = max({cosine}, 0)^K_shi K_spec ⊗ L_spec = {_v(light.specular[0])}"
            yield f"    contribution = {_v(light.contribution[0])}"
        yield f"  I_tot = {_v(ev.total)}" + ("  (clamped to [0, 1])" if t.clamp else "")
    if e.background_weight:
        yield ""
        yield f"background (weight {e.background_weight:.6g}) = {_v(e.background)}"
    yield ""
    yield f"pixel = {_v(e.total)}"
    yield f"rendered = {_v(e.rendered)}   |difference| = {np.max(np.abs(e.total - e.rendered)):.2g}"


TEXTURED_VALUES = ("ambient", "diffuse", "specular", "shininess", "emission")


def _textured_material(material, table, row: int):
    """``material`` with the textured values of its table row (and of that row's back row)."""
    values = lambda r: {name: tuple(float(c) for c in getattr(table, name)[r]) for name in  # noqa: E731
                        ("ambient", "diffuse", "specular", "emission")} | {"shininess": float(table.shininess[r])}
    back = material.back_material.with_(**values(int(table.back[row])), back=None)
    return material.with_(**values(row), back=back)


def explain_pixel(scene, x: int, y: int, renderer: LocalRenderer | None = None) -> PixelExplanation:
    """Every term at pixel (x, y) (column, row from the top) of the local-model render."""
    camera, settings = scene.camera, scene.settings
    if not (0 <= x < camera.width and 0 <= y < camera.height):
        raise ValueError(f"pixel ({x}, {y}) lies outside the {camera.width}x{camera.height} image")
    renderer = renderer or LocalRenderer(scene)
    visibility, geometry = renderer.visibility, renderer.geometry
    mode = settings.shading
    inputs = renderer.inputs(mode)
    samples, height, width = visibility.shape
    sample_weight = 1.0 / samples
    pixel_samples = np.arange(samples) * height * width + y * width + x
    covered = {int(index): position for position, index in enumerate(visibility.sample_index)}

    material_names = [m.name or f"material {i}" for i, m in enumerate(geometry.materials)]
    specular_of = lambda material: settings.specular or material.specular_model or "blinn"  # noqa: E731
    explanation = PixelExplanation(x=x, y=y, mode=mode, convention=settings.convention,
                                   specular=settings.specular or "per material (blinn default)",
                                   background=np.asarray(settings.background, dtype=np.float64),
                                   light_names=[_light_name(k, light) for k, light in enumerate(scene.lights)])

    textured_inputs, table, shading = renderer.textured(inputs, geometry.materials,
                                                       material_table(geometry.materials), mode)

    def evaluate(index: int, label: str, weight: float):
        material = geometry.materials[inputs.material_ids[index]]
        explanation.specular = settings.specular or specular_of(material)
        normals, texels, uv = inputs.normals, {}, None
        if shading is not None and shading.textured[index]:
            material, texels = _textured_material(material, table, int(textured_inputs.material_ids[index])), {
                slot: values[int(np.count_nonzero(shading.textured[:index]))] for slot, values in shading.texels.items()}
            normals, uv = textured_inputs.normals, renderer.surface(mode).uv[index]
        t = reference_terms(inputs.points[index:index + 1], normals[index:index + 1], camera.position,
                            material, scene.lights, global_ambient=settings.global_ambient,
                            specular=settings.specular, convention=settings.convention,
                            local_viewer=settings.local_viewer, viewer_direction=camera.basis()[2],
                            two_sided=settings.two_sided, back_facing=inputs.back_facing[index:index + 1],
                            clamp=settings.clamp, separate_specular=settings.separate_specular)
        textured = {name: getattr(material, name) for name in TEXTURED_VALUES} if texels else {}
        explanation.evaluations.append(Evaluation(label, weight, inputs.points[index], material_names[inputs.material_ids[index]],
                                                  bool(inputs.back_facing[index]), t, texels, uv, textured))

    for s, flat_index in enumerate(pixel_samples):
        if int(flat_index) not in covered:
            explanation.background_weight += sample_weight
            continue
        m = covered[int(flat_index)]
        face = int(visibility.face_ids[m])
        if mode == "phong":
            evaluate(m, f"sample {s} on triangle {face}", sample_weight)
        elif mode == "flat":
            evaluate(face, f"sample {s}: triangle {face} at its centroid", sample_weight)
        else:
            for corner in range(3):
                evaluate(3 * face + corner, f"sample {s}: triangle {face} corner {corner}",
                         sample_weight * float(visibility.barycentric[m, corner]))

    explanation.rendered = renderer.render().image[y, x].astype(np.float64)
    return explanation
