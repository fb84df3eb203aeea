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
    material: object = None                       # the material evaluated (textured where it is)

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
    lights: list = field(default_factory=list)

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


def _metallic_roughness_lines(material):
    """The rule from a glTF material to the classic one, with its numbers (inei.materials.metallic_roughness)."""
    from .materials.metallic_roughness import classic_from_metallic_roughness

    m = material.metallic_roughness
    terms = classic_from_metallic_roughness(m)
    yield (f"  metallic-roughness: c = {_v(m.base_color)}   m = {m.metallic:.6g}   ρ = {m.roughness:.6g}"
           + (f"   textures: {', '.join(sorted(m.textures))}" if m.textures else ""))
    yield f"    F0 = (1 − m) 0.04 + m c = {_v(terms.F0)} = K_spec"
    yield f"    K_diff = K_amb = (1 − m) c = {_v(terms.diffuse)}"
    yield f"    α = max(ρ², α_min) = {terms.alpha:.6g}   K_shi = 2/α² − 2 = {terms.shininess:.6g}"


def _falloff_text(light) -> tuple[str, str]:
    """The formulas of a light's d and C_spot, by its models."""
    d = "1/(s_c + s_l r + s_q r²)"
    if getattr(light, "distance_falloff", "lecture") == "windowed":
        d = "clamp(1 − (r/range)⁴, 0, 1)/r²"
    C_spot = "max(−L·L_dir, 0)^s_exp"
    if getattr(light, "cone_falloff", "lecture") == "smooth":
        C_spot = "t², t = clamp((−L·L_dir − cos θ_o)/(cos θ_i − cos θ_o), 0, 1)"
    return d, C_spot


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
        if ev.material is not None and ev.material.metallic_roughness is not None:
            yield from _metallic_roughness_lines(ev.material)
        yield f"  P = {_v(ev.point)}"
        if ev.texels:
            yield f"  texture coordinates (s, t) = {_v(ev.uv)}"
            for slot, texel in ev.texels.items():
                yield f"    {slot} texel (linear RGBA) = {_v(texel)}"
            description = ev.material.metallic_roughness if ev.material is not None else None
            if description is not None and "metallic_roughness" in ev.texels:
                texel = ev.texels["metallic_roughness"]
                yield (f"    per texel: m = m_factor · B = {description.metallic * texel[2]:.6g}   "
                       f"ρ = ρ_factor · G = {description.roughness * texel[1]:.6g}   (the rule above with these)")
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
            d_text, spot_text = _falloff_text(e.lights[k]) if k < len(e.lights) else _falloff_text(None)
            yield f"    d = {d_text} = {light.attenuation[0]:.6g}   C_spot = {spot_text} = {light.spot[0]:.6g}"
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
                                   light_names=[_light_name(k, light) for k, light in enumerate(scene.lights)],
                                   lights=list(scene.lights))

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
                            local_viewer=settings.local_viewer and not camera.orthographic,
                            viewer_direction=camera.basis()[2],
                            two_sided=settings.two_sided, back_facing=inputs.back_facing[index:index + 1],
                            clamp=settings.clamp, separate_specular=settings.separate_specular)
        textured = {name: getattr(material, name) for name in TEXTURED_VALUES} if texels else {}
        explanation.evaluations.append(Evaluation(label, weight, inputs.points[index], material_names[inputs.material_ids[index]],
                                                  bool(inputs.back_facing[index]), t, texels, uv, textured, material))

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


# --- every integrator ------------------------------------------------------------------------
#
# A progressive integrator's pixel is the mean of its samples, and each sample depends only on
# (seed, pixel, sample index). Rendering the pixel's samples one at a time therefore gives the
# very values the image averages, and with them the standard error of each term buffer.

SHADOW_OFFSET_FRACTION = 1e-5   # shadow rays start this fraction of the scene's size off the surface
SHADOW_RAY_SHRINK = 1.0 - 1e-6  # and stop just short of a point light, as the Whitted tracer's do


@dataclass
class SampledTerm:
    """One term buffer at one pixel: the mean of its samples and its standard error."""

    name: str
    mean: np.ndarray
    standard_error: np.ndarray


@dataclass
class SampledPixel:
    """A progressive integrator's pixel, sample by sample.

    Attributes
    ----------
    values : (N, 3) float
        The N samples of the pixel (a sample that failed numerically counts as black, as in the image).
    terms : dict of str to (N, 3) float
        Each term buffer's samples.
    """

    integrator: str
    x: int
    y: int
    seed: int
    values: np.ndarray
    terms: dict

    @property
    def count(self) -> int:
        return len(self.values)

    def term(self, name: str) -> SampledTerm:
        samples = self.values if name == "pixel" else self.terms[name]
        return SampledTerm(name, samples.mean(axis=0), standard_error(samples))


def standard_error(samples: np.ndarray) -> np.ndarray:
    """σ/√N per channel of (N, 3) samples (0 for a single sample)."""
    n = len(samples)
    return np.std(samples, axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.zeros(samples.shape[1:])


def _progressive_parts(integrator: str, settings):
    """The integrator's settings tuple and term-buffer names."""
    from .integrators import ao, path, whitted

    if integrator == "whitted":
        return whitted.whitted_settings(settings), whitted.AOV_NAMES
    if integrator == "path":
        return path.path_settings(settings), path.AOV_NAMES
    return ao.ao_settings(settings), ao.AOV_NAMES


def sample_pixel(scene, x: int, y: int) -> SampledPixel:
    """Every sample of pixel (x, y) under the scene's progressive integrator (whitted, path or ao)."""
    from .integrators.packed import pack_scene
    from .integrators.tiles import render_tiles, scene_arrays

    settings = scene.settings
    integrator_settings, names = _progressive_parts(settings.integrator, settings)
    arrays = scene_arrays(pack_scene(scene))
    width, height = scene.camera.width, scene.camera.height
    view = (arrays.camera, width, height, arrays.epsilon)
    tile = np.array([[x, y, x + 1, y + 1]], np.int64)
    accumulator = np.zeros((height, width, 3), np.float64)
    buffers = np.zeros((height, width, 3 * len(names)), np.float32)
    values = np.zeros((settings.spp, 3))
    terms = np.zeros((settings.spp, len(names), 3))
    for s in range(settings.spp):
        render_tiles(tile, (s, 1, int(settings.seed)), arrays.tracer, arrays.triangles, arrays.surfaces,
                     arrays.materials, arrays.textures, arrays.lights, view, integrator_settings,
                     (accumulator, buffers, True))
        values[s], terms[s] = accumulator[y, x], buffers[y, x].reshape(-1, 3)
        accumulator[y, x], buffers[y, x] = 0.0, 0.0
    return SampledPixel(settings.integrator, x, y, int(settings.seed), values,
                        {name: terms[:, k] for k, name in enumerate(names)})


def _pm(term: SampledTerm) -> str:
    return _v(term.mean) + " ± " + _v(term.standard_error)


# Which term buffers add up to the pixel, for each progressive integrator.
TERM_SUMS = {
    "whitted": (("local", "reflection", "refraction"),),
    "path": (("emission", "direct", "indirect"), ("emission", "diffuse", "specular")),
    "ao": (),
}
TERM_FORMULAS = {
    "whitted": "I = I_local + K_mirror ⊗ I(R) + K_trans ⊗ (F I(R) + (1 − F) I(T))",
    "path": "L = L_e + ∫ f L cos θ dω, estimated by paths (MIS at every vertex, Russian roulette)",
    "ao": "AO = fraction of cosine-weighted rays that travel ao_distance unblocked",
}


def _sampled_lines(sampled: SampledPixel):
    yield (f"{sampled.count} samples (seed {sampled.seed}); each value is the mean ± its standard error σ/√N")
    for name in sampled.terms:
        yield f"  {name} = {_pm(sampled.term(name))}"
    pixel = sampled.term("pixel")
    yield f"pixel = {_pm(pixel)}"
    for names in TERM_SUMS[sampled.integrator]:
        total = sum(sampled.terms[name].mean(axis=0) for name in names)
        yield (f"  {' + '.join(names)} = {_v(total)}   |difference| = {np.max(np.abs(total - pixel.mean)):.2g}")


@dataclass
class ShadowTest:
    """Whitted's S^k at one point: 1 when nothing lies between the point and light k."""

    light: str
    visible: bool


@dataclass
class WhittedExplanation:
    """Whitted's pixel: the local equation with shadow tests at the local model's samples, then the sampled
    local, reflected and refracted parts."""

    local: PixelExplanation
    shadows: list          # per evaluation, a list of ShadowTest
    shadowed_totals: list  # per evaluation, I_local with S^k applied
    sampled: SampledPixel

    def text(self) -> str:
        return "\n".join(self._lines())

    def _lines(self):
        e = self.local
        yield f"pixel ({e.x}, {e.y}): whitted integrator, {e.specular} specular"
        yield TERM_FORMULAS["whitted"]
        yield "I_local = L_glob ⊗ K_amb + L_emi + Σ_k C_spot^k { I_amb^k + S^k d^k (I_diff^k + I_spec^k) }"
        for ev, shadows, total in zip(e.evaluations, self.shadows, self.shadowed_totals):
            yield ""
            yield f"{ev.label} (weight {ev.weight:.6g}): material {ev.material_name!r}"
            yield f"  P = {_v(ev.point)}   N = {_v(ev.terms.normal[0])}"
            yield f"  L_glob ⊗ K_amb + L_emi = {_v(ev.terms.global_ambient[0] + ev.terms.emission[0])}"
            for k, (light, shadow) in enumerate(zip(ev.terms.lights, shadows)):
                S = 1 if shadow.visible else 0
                state = "unblocked" if shadow.visible else "blocked"
                yield (f"  {shadow.light}: shadow ray {state}, S = {S};   C_spot = {light.spot[0]:.6g}   "
                       f"d = {light.attenuation[0]:.6g}")
                yield (f"    C_spot I_amb = {_v(light.weighted_ambient[0])}   "
                       f"S C_spot d (I_diff + I_spec) = {_v(S * (light.weighted_diffuse[0] + light.weighted_specular[0]))}")
            yield f"  I_local = {_v(total)}"
        if e.background_weight:
            yield ""
            yield f"background (weight {e.background_weight:.6g}) = {_v(e.background)}"
        reference = e.background_weight * np.asarray(e.background, np.float64) + sum(
            (ev.weight * t for ev, t in zip(e.evaluations, self.shadowed_totals)), np.zeros(3))
        yield ""
        yield f"I_local at the local model's sample positions = {_v(reference)}"
        yield "Whitted's own samples (jittered positions, reflected and refracted rays followed):"
        yield from _sampled_lines(self.sampled)


@dataclass
class SampledExplanation:
    """The path tracer's (or ambient occlusion's) pixel: its term buffers with their standard errors."""

    sampled: SampledPixel
    max_depth: int

    def text(self) -> str:
        s = self.sampled
        depth = f", max_depth {self.max_depth}" if s.integrator == "path" else ""
        return "\n".join([f"pixel ({s.x}, {s.y}): {s.integrator} integrator{depth}", TERM_FORMULAS[s.integrator],
                          *_sampled_lines(s)])


def _shadow_tests(scene, renderer: LocalRenderer, explanation: PixelExplanation) -> tuple[list, list]:
    """S^k for every evaluation and light (Embree rays against the merged scene), and I_local with them."""
    from .geometry.visibility import RayCaster

    positions, faces = renderer.geometry.positions, renderer.geometry.faces
    extent = float(np.ptp(positions, axis=0).max()) if len(positions) else 1.0
    offset = SHADOW_OFFSET_FRACTION * max(extent, 1.0)
    caster = RayCaster(positions, faces) if len(faces) else None
    shadows, totals = [], []
    for ev in explanation.evaluations:
        t = ev.terms
        normal = t.normal[0]
        tests = []
        total = t.global_ambient[0] + t.emission[0]
        for k, light in enumerate(t.lights):
            to_light, distance = light.to_light[0], float(light.distance[0])
            side = normal if np.dot(normal, to_light) >= 0 else -normal
            origin = np.asarray(ev.point, np.float64) + offset * side
            far = distance * SHADOW_RAY_SHRINK if np.isfinite(distance) else np.inf
            blocked = bool(caster.occluded(origin[None], to_light[None], np.array([far]))[0]) if caster else False
            tests.append(ShadowTest(explanation.light_names[k], not blocked))
            total = total + light.weighted_ambient[0]
            if not blocked:
                total = total + light.weighted_diffuse[0] + light.weighted_specular[0]
        shadows.append(tests)
        totals.append(total)
    return shadows, totals


def explain(scene, x: int, y: int):
    """Explain pixel (x, y) with the scene's own integrator (``scene.settings.integrator``), never another.

    Returns a :class:`PixelExplanation` (local), :class:`WhittedExplanation` (whitted) or
    :class:`SampledExplanation` (path, ao); each has ``text()``.
    """
    integrator = scene.settings.integrator
    if integrator == "local":
        return explain_pixel(scene, x, y)
    if not (0 <= x < scene.camera.width and 0 <= y < scene.camera.height):
        raise ValueError(f"pixel ({x}, {y}) lies outside the {scene.camera.width}x{scene.camera.height} image")
    sampled = sample_pixel(scene, x, y)
    if integrator != "whitted":
        return SampledExplanation(sampled, int(scene.settings.max_depth))
    # Whitted's local part is the lecture's equation with V toward the eye and no clamping
    as_local = scene.with_settings(integrator="local", convention="lecture", local_viewer=True, clamp=False,
                                   separate_specular=False)
    renderer = LocalRenderer(as_local)
    local = explain_pixel(as_local, x, y, renderer)
    shadows, totals = _shadow_tests(as_local, renderer, local)
    return WhittedExplanation(local, shadows, totals, sampled)
