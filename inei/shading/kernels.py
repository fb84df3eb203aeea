"""Fused, compiled shading kernels: the reference's equation for many points at once.

These kernels compute exactly what :func:`inei.shading.reference.terms` and
:func:`~inei.shading.reference.shade` compute, in float32 and in one pass over the points,
so that a frame of a million pixels and eight lights shades in milliseconds. The reference
is the readable twin; read it for the maths. Each term here carries the same name.

N, L, V, R and H are unit world-space vectors pointing *away* from the shaded point
(L toward the light, V toward the eye), as in the reference.

Layout
------
Lights and materials are packed once into small tables of contiguous arrays
(:class:`LightTable`, :class:`MaterialTable`). Points are shaded in blocks of
``BLOCK_SIZE``: a prologue gathers each point's normal, V and material into block-local
structure-of-arrays scratch rows; then, for each light, one branch-free loop over the
block's points accumulates that light's colours, weighted by its factors; an epilogue
applies the material and the clamping. The per-light loop is what the compiler
vectorises (8 float32 lanes: LLVM prefers 256-bit vectors on this Xeon), which is why
max(x, 0)^K is :func:`positive_power`, exp2/log2 polynomials, rather than libm's
``powf``: LLVM vectorises calls to ``powf`` only with Intel's SVML, which needs an
SVML-patched llvmlite, and the PyPI wheels are not (``numba -s``: "llvmlite Using SVML
Patched LLVM: False"; installing ``intel-cmplr-lib-rt`` changes nothing). Blocks are
spread over the cores by threads (:func:`inei.workers.run_workers`; the workers release the GIL).

The kernels take a handful of named bundles, never loose arrays: the light table, the
material table, :class:`KernelSettings` (from :class:`ShadingSettings`), :class:`ShadedPoints`,
and the outputs (the flat beauty, or :class:`TermBuffers`). Each worker, and each light
within a block, reads what it needs from them before its loops, so that the vectorised
loops see plain arrays and scalars. The AOV kernel's time goes mostly into writing the term
buffers. Timings: ``docs/performance.md``.

Re-shading with cached visibility is :func:`shade_gbuffer` on a :class:`GBuffer`: only
the kernel runs, plus the packing of a few tiny tables.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Optional, Sequence

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from ..compile_aside import compile_aside
from ..inlined import inlined
from ..lights import LOCAL_LIGHT_TYPES, LightTable, LocalLight, pack_lights
from ..lights.kinds import DIRECTIONAL, POINT, SPOT  # noqa: F401
from ..materials import Material, MaterialTable, pack_materials
from ..lights.falloff import ATTENUATION_DENOMINATOR_FLOOR, SMOOTH, SMOOTH_CONE_MIN_WIDTH, WINDOWED
from ..unowned import unowned, unowned_fields
from ..workers import run_workers
from .reference import CONVENTIONS, SPECULAR_MODELS


# Points per block: the block's scratch rows (SCRATCH_ROWS × BLOCK_SIZE float32) stay in L1.
BLOCK_SIZE = 256
# Smallest positive float32 (normal): max(x, 0)^K for 0 < x < this is taken at this.
FLOAT32_TINY = np.float32(np.finfo(np.float32).tiny)
# Below this exponent exp2 underflows float32 and gives 0.
EXP2_UNDERFLOW = np.float32(-126.0)

_f32 = np.float32
_FLOOR = _f32(ATTENUATION_DENOMINATOR_FLOOR)
_SMOOTH_CONE_MIN_WIDTH = _f32(SMOOTH_CONE_MIN_WIDTH)

KERNEL_OPTIONS = dict(fastmath=True, cache=True, nogil=True, error_model="numpy", no_cfunc_wrapper=True)
# Helpers are compiled once each and inlined by LLVM into the kernel (inei.inlined), so that
# the per-light loop still vectorises.
HELPER_OPTIONS = dict(fastmath=True, error_model="numpy")


# --- packed tables --------------------------------------------------------------------

def light_table(lights: Sequence[LocalLight]) -> LightTable:
    """Directional, point and spot lights packed in float32 for these kernels."""
    for light in lights:
        if not isinstance(light, LOCAL_LIGHT_TYPES):
            raise TypeError(f"not a light of the local model: {light!r}")
    return pack_lights(lights, np.float32)


def material_table(materials: Sequence[Material]) -> MaterialTable:
    """Materials (with their back materials) packed in float32 for these kernels."""
    return pack_materials(materials, dtype=np.float32)


@dataclass(frozen=True)
class ShadingSettings:
    """The render settings the equation depends on (the keywords of ``reference.terms``).

    Attributes
    ----------
    specular : {"blinn", "phong"} or None
        Override of every material's highlight model; ``None``: the material's, else Blinn.
    convention : {"lecture", "opengl"}
    local_viewer : bool
        False makes V the constant ``viewer_direction`` (the camera's backward axis).
    viewer_direction : (3,) float or None
    global_ambient : (3,) float
        L_glob.
    two_sided : bool
        Light back faces with the flipped normal and the back material.
    clamp : bool or None
        Clamp to [0, 1]; ``None``: the convention's default (only ``opengl`` clamps).
    separate_specular : bool
        With clamping, clamp(clamp(primary) + clamp(secondary)).
    """

    specular: Optional[str] = None
    convention: str = "lecture"
    local_viewer: bool = True
    viewer_direction: Optional[tuple] = None
    global_ambient: tuple = (0.0, 0.0, 0.0)
    two_sided: bool = False
    clamp: Optional[bool] = None
    separate_specular: bool = False

    def __post_init__(self):
        if self.convention not in CONVENTIONS:
            raise ValueError(f"convention must be one of {CONVENTIONS}, got {self.convention!r}")
        if self.specular is not None and self.specular not in SPECULAR_MODELS:
            raise ValueError(f"specular must be one of {SPECULAR_MODELS}, got {self.specular!r}")
        if not self.local_viewer and self.viewer_direction is None:
            raise ValueError("local_viewer=False needs viewer_direction (the camera's backward axis)")

    @property
    def clamps(self) -> bool:
        return (self.convention == "opengl") if self.clamp is None else bool(self.clamp)


@dataclass
class GBuffer:
    """Cached visibility for re-shading: the covered samples only, compacted (P points).

    Attributes
    ----------
    points : (P, 3) float32
        World-space positions.
    normals : (P, 3) float32
        Shading normals as seen from the front (the kernel normalises them and flips
        them on back faces under two-sided lighting).
    material_ids : (P,) int32
        Index into the MaterialTable.
    back_facing : (P,) bool
        Which points are seen from behind.
    """

    points: np.ndarray
    normals: np.ndarray
    material_ids: np.ndarray
    back_facing: np.ndarray

    def __post_init__(self):
        self.points = np.ascontiguousarray(self.points, np.float32).reshape(-1, 3)
        self.normals = np.ascontiguousarray(self.normals, np.float32).reshape(-1, 3)
        self.material_ids = np.ascontiguousarray(self.material_ids, np.int32).reshape(-1)
        self.back_facing = np.ascontiguousarray(self.back_facing, np.bool_).reshape(-1)
        if len(self.material_ids) and self.material_ids.min() < 0:
            raise ValueError("material_ids must be >= 0")
        self.max_material_id = int(self.material_ids.max()) if len(self.material_ids) else -1

    def __len__(self) -> int:
        return len(self.points)


@dataclass
class ShadingAOVs:
    """Every term of the equation per point; see :func:`shade_points_with_aovs`.

    ``emission + global_ambient + Σ_k (ambient[k] + diffuse[k] + specular[k])`` is the
    unclamped beauty; the per-light terms are the reference's ``LightTerms.weighted_*``.

    Attributes
    ----------
    beauty : (N, 3) float32
        I_tot, clamped as the settings say.
    emission, global_ambient : (N, 3) float32
        L_emi and L_glob ⊗ K_amb.
    ambient, diffuse, specular : (K, N, 3) float32
        Per light: C_spot I_amb (OpenGL: d C_spot I_amb), C_spot d I_diff, C_spot d I_spec.
    spot, attenuation : (K, N) float32
        C_spot and d per light.
    """

    beauty: np.ndarray
    emission: np.ndarray
    global_ambient: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    spot: np.ndarray
    attenuation: np.ndarray


# --- what the kernels take: named bundles of read-only arrays ----------------------------

class ShadedPoints(NamedTuple):
    """The points to shade (N of them), flattened and read-only, with the eye.

    Attributes
    ----------
    points : (3N,) float32
        World-space positions: x, y, z of point i at [3i], [3i + 1], [3i + 2].
    normals : (3N,) float32
        Normals N as seen from the front, flattened the same way (not necessarily unit).
    material_ids : (N,) int32
        Row of each point's (front) material in the MaterialTable.
    back_facing : (N,) bool, or (1,) when ``has_back_facing`` is False
        Which points are seen from behind.
    has_back_facing : bool
        False: two-sided lighting takes a point as back-facing where N·V < 0.
    eye : (3,) float32
        Eye position.
    """

    points: np.ndarray
    normals: np.ndarray
    material_ids: np.ndarray
    back_facing: np.ndarray
    has_back_facing: bool
    eye: np.ndarray


class KernelSettings(NamedTuple):
    """:class:`ShadingSettings` as the kernels take them (see :func:`kernel_settings`).

    Attributes
    ----------
    local_viewer : bool
        V = normalize(eye − P); else V = ``viewer_direction``.
    viewer_direction : (3,) float32
        The unit constant V (zero under a local viewer).
    two_sided : bool
        Back faces get the flipped normal and the back material.
    opengl : bool
        The OpenGL convention: d also weights I_amb, the f rule, and a 180° cutoff means C_spot = 1.
    clamp : bool
        Clamp I_tot to [0, 1] (the convention's default resolved).
    separate_specular : bool
        With clamping, clamp(clamp(primary) + clamp(secondary)).
    global_ambient : (3,) float32
        L_glob.
    """

    local_viewer: bool
    viewer_direction: np.ndarray
    two_sided: bool
    opengl: bool
    clamp: bool
    separate_specular: bool
    global_ambient: np.ndarray


class ShadedLights(NamedTuple):
    """The columns of a :class:`~inei.lights.LightTable` that the equation reads, same names.

    The whole table also holds the path tracer's columns; a kernel that took them all would
    pass (and compile the unboxing of) three times as many arrays.
    """

    kind: np.ndarray
    position: np.ndarray
    direction: np.ndarray
    attenuation: np.ndarray
    spot_exponent: np.ndarray
    cos_cutoff: np.ndarray
    distance_model: np.ndarray
    inverse_range: np.ndarray
    cone_model: np.ndarray
    cos_inner: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray


class ShadedMaterials(NamedTuple):
    """The columns of a :class:`~inei.materials.MaterialTable` that the equation reads, same names."""

    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    emission: np.ndarray
    shininess: np.ndarray
    phong: np.ndarray
    back: np.ndarray


class TermBuffers(NamedTuple):
    """The AOV kernel's outputs: flat views of a :class:`ShadingAOVs`' arrays, same names.

    (N, 3) arrays as (3N,), (K, N, 3) as (3KN,) and (K, N) as (KN,), float32.
    """

    beauty: np.ndarray
    emission: np.ndarray
    global_ambient: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    spot: np.ndarray
    attenuation: np.ndarray


class LightConstants(NamedTuple):
    """One light's constants as float32 scalars, read before the per-point loop over a block.

    Attributes
    ----------
    position : (x, y, z)
        Of a point or spot light.
    to_light : (x, y, z)
        The constant L of a directional light: −direction (the table stores the way the light travels).
    spot_axis : (x, y, z)
        L_dir of a spot light.
    spot_exponent, cos_cutoff : float32
        s_exp and cos(cutoff) (−1: no cone); a smooth cone's outer cosine.
    attenuation : (s_c, s_l, s_q)
    windowed : bool
        d is the windowed inverse square, with ``inverse_range`` (0: no range).
    smooth_cone : bool
        C_spot is the smooth cone from ``cos_cutoff`` to ``cos_inner``.
    """

    position: tuple
    to_light: tuple
    spot_axis: tuple
    spot_exponent: float
    cos_cutoff: float
    attenuation: tuple
    windowed: bool
    inverse_range: float
    smooth_cone: bool
    cos_inner: float


# --- vectorisable scalar maths ----------------------------------------------------------

@intrinsic
def _exponent(typingctx, x):
    """The unbiased binary exponent of a normal float32, as a float32 (frexp's, minus 1)."""
    if x != types.float32:
        return None

    def codegen(context, builder, signature, args):
        int32 = ir.IntType(32)
        bits = builder.bitcast(args[0], int32)
        biased = builder.and_(builder.lshr(bits, ir.Constant(int32, 23)), ir.Constant(int32, 0xFF))
        return builder.sitofp(builder.sub(biased, ir.Constant(int32, 127)), ir.FloatType())
    return types.float32(types.float32), codegen


@intrinsic
def _mantissa(typingctx, x):
    """The significand of a normal float32, in [1, 2): x = mantissa · 2^exponent."""
    if x != types.float32:
        return None

    def codegen(context, builder, signature, args):
        int32 = ir.IntType(32)
        bits = builder.bitcast(args[0], int32)
        bits = builder.or_(builder.and_(bits, ir.Constant(int32, 0x7FFFFF)), ir.Constant(int32, 0x3F800000))
        return builder.bitcast(bits, ir.FloatType())
    return types.float32(types.float32), codegen


@intrinsic
def _power_of_two(typingctx, n):
    """2^n for a whole float32 n in [-126, 127]."""
    if n != types.float32:
        return None

    def codegen(context, builder, signature, args):
        int32 = ir.IntType(32)
        biased = builder.add(builder.fptosi(args[0], int32), ir.Constant(int32, 127))
        return builder.bitcast(builder.shl(biased, ir.Constant(int32, 23)), ir.FloatType())
    return types.float32(types.float32), codegen


@inlined(**HELPER_OPTIONS)
def _log2(x):
    """log2(x) for a normal positive float32 (Cephes logf polynomial, about 1 ulp)."""
    exponent = _exponent(x)
    mantissa = _mantissa(x)  # in [1, 2)
    if mantissa > _f32(1.41421356):  # centre on 1: mantissa in [√½, √2)
        mantissa = mantissa * _f32(0.5)
        exponent = exponent + _f32(1.0)
    f = mantissa - _f32(1.0)
    z = f * f
    p = _f32(7.0376836292e-2)
    p = p * f - _f32(1.1514610310e-1)
    p = p * f + _f32(1.1676998740e-1)
    p = p * f - _f32(1.2420140846e-1)
    p = p * f + _f32(1.4249322787e-1)
    p = p * f - _f32(1.6668057665e-1)
    p = p * f + _f32(2.0000714765e-1)
    p = p * f - _f32(2.4999993993e-1)
    p = p * f + _f32(3.3333331174e-1)
    log_mantissa = f + (f * z * p - _f32(0.5) * z)  # ln(1 + f)
    return log_mantissa * _f32(1.4426950408889634) + exponent


@inlined(**HELPER_OPTIONS)
def _exp2(y):
    """2^y for y <= 127 (Cephes exp2f polynomial, about 1 ulp); 0 below 2^-126."""
    if y < EXP2_UNDERFLOW:
        return _f32(0.0)
    whole = np.floor(y + _f32(0.5))
    f = y - whole  # in [-½, ½]
    p = _f32(1.535336188319500e-4)
    p = p * f + _f32(1.339887440266574e-3)
    p = p * f + _f32(9.618437357674640e-3)
    p = p * f + _f32(5.550332471162809e-2)
    p = p * f + _f32(2.402264791363012e-1)
    p = p * f + _f32(6.931472028550421e-1)
    return (_f32(1.0) + f * p) * _power_of_two(whole)


@inlined(**HELPER_OPTIONS)
def positive_power(base, exponent):
    """max(base, 0)^exponent with 0^0 = 1, in float32 (the lecture's max(x, 0)^K_shi)."""
    if base > _f32(0.0):
        return _exp2(exponent * _log2(max(base, FLOAT32_TINY)))
    return _f32(1.0) if exponent == _f32(0.0) else _f32(0.0)


@inlined(**HELPER_OPTIONS)
def _inverse_length(x, y, z):
    """1/|v|, and 0 for the zero vector (so normalising it leaves it zero)."""
    length = np.sqrt(x * x + y * y + z * z)
    return _f32(1.0) / length if length > _f32(0.0) else _f32(0.0)


@inlined(**HELPER_OPTIONS)
def _clamp01(x):
    return min(max(x, _f32(0.0)), _f32(1.0))


# --- the per-point, per-light terms -----------------------------------------------------

@inlined(**HELPER_OPTIONS)
def _light_constants(lights, k):
    """Row ``k`` of the light table as :class:`LightConstants`."""
    position, direction, attenuation = lights.position, lights.direction, lights.attenuation
    return LightConstants(
        position=(position[k, 0], position[k, 1], position[k, 2]),
        to_light=(-direction[k, 0], -direction[k, 1], -direction[k, 2]),
        spot_axis=(direction[k, 0], direction[k, 1], direction[k, 2]),
        spot_exponent=lights.spot_exponent[k], cos_cutoff=lights.cos_cutoff[k],
        attenuation=(attenuation[k, 0], attenuation[k, 1], attenuation[k, 2]),
        windowed=lights.distance_model[k] == WINDOWED, inverse_range=lights.inverse_range[k],
        smooth_cone=lights.cone_model[k] == SMOOTH, cos_inner=lights.cos_inner[k])


@inlined(**HELPER_OPTIONS)
def _light_factors(P, N, V, K_shi, is_phong, light, opengl, is_local, is_spot):
    """One light at one point: (C_spot, d, max(N·L, 0), specular factor), all scalars.

    P, N and V are (x, y, z) tuples, K_shi and ``is_phong`` (Phong or Blinn-Phong) the
    material's; ``light`` is a :class:`LightConstants`. The specular factor is
    max(N·H, 0)^K_shi (Blinn) or max(R·V, 0)^K_shi (Phong), times the f rule (1 if N·L > 0,
    else 0) for the ``opengl`` convention. d and C_spot are the float32 twins of
    :func:`inei.lights.falloff.distance_attenuation` and :func:`~inei.lights.falloff.spot_factor`.
    """
    P_x, P_y, P_z = P
    N_x, N_y, N_z = N
    V_x, V_y, V_z = V
    # L and d: toward a positional light with d = 1/(s_c + s_l r + s_q r²) or
    # clamp(1 − (r/range)⁴, 0, 1)/r², or constant.
    if is_local:
        position_x, position_y, position_z = light.position
        s_c, s_l, s_q = light.attenuation
        L_x, L_y, L_z = position_x - P_x, position_y - P_y, position_z - P_z
        r = np.sqrt(L_x * L_x + L_y * L_y + L_z * L_z)
        inverse_r = _f32(1.0) / r if r > _f32(0.0) else _f32(0.0)
        L_x, L_y, L_z = L_x * inverse_r, L_y * inverse_r, L_z * inverse_r
        d_lecture = _f32(1.0) / max(s_c + s_l * r + s_q * r * r, _FLOOR)
        ratio = r * light.inverse_range
        window = _clamp01(_f32(1.0) - ratio * ratio * ratio * ratio)
        d_windowed = window / max(r * r, _FLOOR)
        d = d_windowed if light.windowed else d_lecture
    else:
        L_x, L_y, L_z = light.to_light
        d = _f32(1.0)
    # C_spot = max(−L·L_dir, 0)^s_exp inside the cone, 0 outside; or the smooth cone's t².
    C_spot = _f32(1.0)
    if is_spot:
        spot_x, spot_y, spot_z = light.spot_axis
        cos_cutoff = light.cos_cutoff
        cos_to_axis = -(L_x * spot_x + L_y * spot_y + L_z * spot_z)
        inside = cos_to_axis >= cos_cutoff or cos_cutoff <= _f32(-1.0)
        C_lecture = positive_power(cos_to_axis, light.spot_exponent) if inside else _f32(0.0)
        t = _clamp01((cos_to_axis - cos_cutoff) / max(light.cos_inner - cos_cutoff, _SMOOTH_CONE_MIN_WIDTH))
        C_spot = t * t if light.smooth_cone else C_lecture
    N_dot_L = N_x * L_x + N_y * L_y + N_z * L_z
    # Phong: R = 2(L·N)N − L; Blinn-Phong: H = (L + V)/|L + V|.
    R_x = _f32(2.0) * N_dot_L * N_x - L_x
    R_y = _f32(2.0) * N_dot_L * N_y - L_y
    R_z = _f32(2.0) * N_dot_L * N_z - L_z
    R_dot_V = R_x * V_x + R_y * V_y + R_z * V_z
    H_x, H_y, H_z = L_x + V_x, L_y + V_y, L_z + V_z
    N_dot_H = (N_x * H_x + N_y * H_y + N_z * H_z) * _inverse_length(H_x, H_y, H_z)
    cosine = R_dot_V if is_phong else N_dot_H
    specular = positive_power(cosine, K_shi)
    if opengl and not N_dot_L > _f32(0.0):  # the spec's f_i rule
        specular = _f32(0.0)
    return C_spot, d, max(N_dot_L, _f32(0.0)), specular


# A block's scratch is one flat float32 array of SCRATCH_ROWS rows of BLOCK_SIZE; these are
# the rows' offsets. Constant offsets let the compiler prove that the rows never overlap, so
# it vectorises the loops over a block without run-time alias checks.
SCRATCH_ROWS = 24
(_PX, _PY, _PZ, _NX, _NY, _NZ, _VX, _VY, _VZ, _SHININESS, _IS_PHONG,
 # Σ_k of the light colours weighted by the light's factors (material applied at the end):
 # ambient Σ w_amb L_amb, diffuse Σ C_spot d max(N·L, 0) L_diff, specular Σ C_spot d (...)^K_shi L_spec.
 _AMBIENT_R, _AMBIENT_G, _AMBIENT_B, _DIFFUSE_R, _DIFFUSE_G, _DIFFUSE_B,
 _SPECULAR_R, _SPECULAR_G, _SPECULAR_B,
 # One light's factors (the AOV kernel): C_spot, d, max(N·L, 0) and the specular factor.
 _C_SPOT, _D, _N_DOT_L, _SPECULAR_FACTOR) = (row * BLOCK_SIZE for row in range(SCRATCH_ROWS))

# Point arrays reach the kernels flattened, (3N,) for (N, 3), and each block takes a slice:
# x, y, z of point i at [3i], [3i + 1], [3i + 2]. A constant stride of 3 vectorises as
# interleaved loads; a 2-D array's run-time row stride would not.


@inlined(**HELPER_OPTIONS)
def _gather_block(scratch, rows, start, count, shaded, materials, settings):
    """Fill a block's scratch rows with P, N (flipped on back faces), V, K_shi and the model,
    and zero the sums; ``rows`` gets each point's material row (back rows on back faces).

    Returns the block's one material row, or -1 if its points have several.
    """
    eye_x, eye_y, eye_z = shaded.eye[0], shaded.eye[1], shaded.eye[2]
    viewer_direction = settings.viewer_direction
    fixed_V_x, fixed_V_y, fixed_V_z = viewer_direction[0], viewer_direction[1], viewer_direction[2]
    local_viewer = settings.local_viewer
    block_points = shaded.points[3 * start:3 * (start + count)]
    block_normals = shaded.normals[3 * start:3 * (start + count)]
    block_ids = shaded.material_ids[start:start + count]
    # P, the unit N and V.
    for i in range(count):
        P_x, P_y, P_z = block_points[3 * i], block_points[3 * i + 1], block_points[3 * i + 2]
        N_x, N_y, N_z = block_normals[3 * i], block_normals[3 * i + 1], block_normals[3 * i + 2]
        inverse = _inverse_length(N_x, N_y, N_z)
        scratch[_PX + i] = P_x
        scratch[_PY + i] = P_y
        scratch[_PZ + i] = P_z
        scratch[_NX + i] = N_x * inverse
        scratch[_NY + i] = N_y * inverse
        scratch[_NZ + i] = N_z * inverse
        if local_viewer:
            V_x, V_y, V_z = eye_x - P_x, eye_y - P_y, eye_z - P_z
            inverse = _inverse_length(V_x, V_y, V_z)
            scratch[_VX + i] = V_x * inverse
            scratch[_VY + i] = V_y * inverse
            scratch[_VZ + i] = V_z * inverse
        else:
            scratch[_VX + i] = fixed_V_x
            scratch[_VY + i] = fixed_V_y
            scratch[_VZ + i] = fixed_V_z
    # Two-sided lighting: back faces get the flipped normal and the back material's row.
    if settings.two_sided:
        has_back_facing = shaded.has_back_facing
        back_row = materials.back
        block_back_facing = shaded.back_facing[start:start + count] if has_back_facing else shaded.back_facing
        for i in range(count):
            if has_back_facing:
                back = block_back_facing[i]
            else:
                back = (scratch[_NX + i] * scratch[_VX + i] + scratch[_NY + i] * scratch[_VY + i]
                        + scratch[_NZ + i] * scratch[_VZ + i]) < _f32(0.0)
            sign = _f32(-1.0) if back else _f32(1.0)
            scratch[_NX + i] *= sign
            scratch[_NY + i] *= sign
            scratch[_NZ + i] *= sign
            rows[i] = back_row[block_ids[i]] if back else block_ids[i]
    else:
        for i in range(count):
            rows[i] = block_ids[i]
    # K_shi and the model; a block of one material (the common case) needs no gathers.
    shininess, is_phong = materials.shininess, materials.phong
    uniform_row = rows[0]
    for i in range(count):
        if rows[i] != uniform_row:
            uniform_row = -1
    if uniform_row >= 0:
        K_shi = shininess[uniform_row]
        phong = _f32(1.0) if is_phong[uniform_row] else _f32(0.0)
        for i in range(count):
            scratch[_SHININESS + i] = K_shi
            scratch[_IS_PHONG + i] = phong
    else:
        for i in range(count):
            row = rows[i]
            scratch[_SHININESS + i] = shininess[row]
            scratch[_IS_PHONG + i] = _f32(1.0) if is_phong[row] else _f32(0.0)
    for i in range(_AMBIENT_R, _AMBIENT_R + 9 * BLOCK_SIZE):
        scratch[i] = _f32(0.0)
    return uniform_row


@inlined(**HELPER_OPTIONS)
def _point_factors(scratch, i, light, opengl, is_local, is_spot):
    """:func:`_light_factors` at the block's point ``i``, read from its scratch rows."""
    return _light_factors(
        (scratch[_PX + i], scratch[_PY + i], scratch[_PZ + i]),
        (scratch[_NX + i], scratch[_NY + i], scratch[_NZ + i]),
        (scratch[_VX + i], scratch[_VY + i], scratch[_VZ + i]),
        scratch[_SHININESS + i], scratch[_IS_PHONG + i] > _f32(0.0), light, opengl, is_local, is_spot)


@inlined(**HELPER_OPTIONS)
def _accumulate_light(scratch, count, lights, k, opengl, is_local, is_spot):
    """Add light ``k``'s weighted colours to a block's sums (the vectorised loop)."""
    light = _light_constants(lights, k)
    L_amb_r, L_amb_g, L_amb_b = lights.ambient[k, 0], lights.ambient[k, 1], lights.ambient[k, 2]
    L_diff_r, L_diff_g, L_diff_b = lights.diffuse[k, 0], lights.diffuse[k, 1], lights.diffuse[k, 2]
    L_spec_r, L_spec_g, L_spec_b = lights.specular[k, 0], lights.specular[k, 1], lights.specular[k, 2]
    for i in range(count):
        C_spot, d, N_dot_L, specular = _point_factors(scratch, i, light, opengl, is_local, is_spot)
        weight = C_spot * d
        ambient_weight = weight if opengl else C_spot
        diffuse_weight = weight * N_dot_L
        specular_weight = weight * specular
        scratch[_AMBIENT_R + i] += ambient_weight * L_amb_r
        scratch[_AMBIENT_G + i] += ambient_weight * L_amb_g
        scratch[_AMBIENT_B + i] += ambient_weight * L_amb_b
        scratch[_DIFFUSE_R + i] += diffuse_weight * L_diff_r
        scratch[_DIFFUSE_G + i] += diffuse_weight * L_diff_g
        scratch[_DIFFUSE_B + i] += diffuse_weight * L_diff_b
        scratch[_SPECULAR_R + i] += specular_weight * L_spec_r
        scratch[_SPECULAR_G + i] += specular_weight * L_spec_g
        scratch[_SPECULAR_B + i] += specular_weight * L_spec_b


@inlined(**HELPER_OPTIONS)
def _light_factor_rows(scratch, count, lights, k, opengl):
    """Light ``k``'s factors at a block's points into the _C_SPOT, _D, _N_DOT_L and
    _SPECULAR_FACTOR rows (the vectorised loop of the AOV kernel; one copy for every kind)."""
    light = _light_constants(lights, k)
    is_local = lights.kind[k] != DIRECTIONAL
    is_spot = _has_spot_factor(lights.kind[k], light.cos_cutoff, opengl)
    for i in range(count):
        C_spot, d, N_dot_L, specular = _point_factors(scratch, i, light, opengl, is_local, is_spot)
        scratch[_C_SPOT + i] = C_spot
        scratch[_D + i] = d
        scratch[_N_DOT_L + i] = N_dot_L
        scratch[_SPECULAR_FACTOR + i] = specular


@inlined(**HELPER_OPTIONS)
def _has_spot_factor(kind, cos_cutoff, opengl):
    """Whether C_spot is computed: spot lights, except OpenGL's 180° cutoff (C_spot = 1 there;
    a smooth cone's outer cutoff is at most 90°)."""
    return kind == SPOT and not (opengl and cos_cutoff <= _f32(-1.0))


@inlined(**HELPER_OPTIONS)
def _accumulate_lights(scratch, count, lights, opengl, spot_lights):
    """Σ_k over every light. Lights with a spot factor get their own copy of the loop (its
    power function would cost every other light as much again); ``spot_lights`` None (no
    spot light in the table) leaves that copy out of the compiled kernel."""
    kind, cos_cutoff = lights.kind, lights.cos_cutoff
    for k in range(kind.shape[0]):
        if spot_lights is not None:
            if _has_spot_factor(kind[k], cos_cutoff[k], opengl):
                _accumulate_light(scratch, count, lights, k, opengl, True, True)
                continue
        _accumulate_light(scratch, count, lights, k, opengl, kind[k] != DIRECTIONAL, False)


@inlined(**HELPER_OPTIONS)
def _total(primary, secondary, clamp, separate_specular):
    """I_tot from the primary (all but specular) and secondary (specular) sums, clamped as asked."""
    if not clamp:
        return primary + secondary
    if separate_specular:
        return _clamp01(_clamp01(primary) + _clamp01(secondary))
    return _clamp01(primary + secondary)


@inlined(**HELPER_OPTIONS)
def _write_totals(scratch, rows, uniform_row, count, start, materials, settings, out):
    """I_tot = L_emi + K_amb ⊗ (L_glob + Σ ambient) + K_diff ⊗ Σ diffuse + K_spec ⊗ Σ specular,
    into the block's slice of the flat ``out``."""
    K_amb, K_diff, K_spec, L_emi = materials.ambient, materials.diffuse, materials.specular, materials.emission
    L_glob = settings.global_ambient
    clamp, separate_specular = settings.clamp, settings.separate_specular
    block_out = out[3 * start:3 * (start + count)]
    if uniform_row >= 0:
        row = uniform_row
        E_r, E_g, E_b = L_emi[row, 0], L_emi[row, 1], L_emi[row, 2]
        Ka_r, Ka_g, Ka_b = K_amb[row, 0], K_amb[row, 1], K_amb[row, 2]
        Kd_r, Kd_g, Kd_b = K_diff[row, 0], K_diff[row, 1], K_diff[row, 2]
        Ks_r, Ks_g, Ks_b = K_spec[row, 0], K_spec[row, 1], K_spec[row, 2]
        G_r, G_g, G_b = L_glob[0], L_glob[1], L_glob[2]
        for i in range(count):
            block_out[3 * i] = _total(
                E_r + Ka_r * (G_r + scratch[_AMBIENT_R + i]) + Kd_r * scratch[_DIFFUSE_R + i],
                Ks_r * scratch[_SPECULAR_R + i], clamp, separate_specular)
            block_out[3 * i + 1] = _total(
                E_g + Ka_g * (G_g + scratch[_AMBIENT_G + i]) + Kd_g * scratch[_DIFFUSE_G + i],
                Ks_g * scratch[_SPECULAR_G + i], clamp, separate_specular)
            block_out[3 * i + 2] = _total(
                E_b + Ka_b * (G_b + scratch[_AMBIENT_B + i]) + Kd_b * scratch[_DIFFUSE_B + i],
                Ks_b * scratch[_SPECULAR_B + i], clamp, separate_specular)
    else:
        for i in range(count):
            row = rows[i]
            for c in range(3):
                offset = c * BLOCK_SIZE + i
                primary = (L_emi[row, c] + K_amb[row, c] * (L_glob[c] + scratch[_AMBIENT_R + offset])
                           + K_diff[row, c] * scratch[_DIFFUSE_R + offset])
                secondary = K_spec[row, c] * scratch[_SPECULAR_R + offset]
                block_out[3 * i + c] = _total(primary, secondary, clamp, separate_specular)


@inlined(**HELPER_OPTIONS)
def _unowned_inputs(shaded, lights, materials, settings):
    """The input bundles rebuilt from :func:`~inei.unowned.unowned` views (the kernel's caller
    keeps the arrays alive).

    Each block and each light takes arrays out of the bundles; taken from the owners, every
    one would be reference-counted atomically, on counters that both workers share.
    """
    return unowned_fields(shaded), unowned_fields(lights), unowned_fields(materials), unowned_fields(settings)


@njit(**KERNEL_OPTIONS)
def _shade_worker(worker, worker_count, shaded, lights, materials, settings, out, spot_lights, own):
    """One worker's share of the beauty kernel: every worker_count-th block, from ``worker``.

    ``spot_lights``: True where the table holds a spot light, else None. numba removes a
    branch on ``is None`` as it compiles, so a scene without spot lights compiles a kernel
    without their loop (a bool would be known only when the kernel runs). ``own``: the
    worker's :class:`BlockScratch`."""
    shaded, lights, materials, settings = _unowned_inputs(shaded, lights, materials, settings)
    out = unowned(out)
    scratch, rows = own.values, own.rows
    point_count = shaded.material_ids.shape[0]
    block_count = (point_count + BLOCK_SIZE - 1) // BLOCK_SIZE
    for block in range(worker, block_count, worker_count):
        start = block * BLOCK_SIZE
        count = min(BLOCK_SIZE, point_count - start)
        uniform_row = _gather_block(scratch, rows, start, count, shaded, materials, settings)
        _accumulate_lights(scratch, count, lights, settings.opengl, spot_lights)
        _write_totals(scratch, rows, uniform_row, count, start, materials, settings, out)


@njit(**KERNEL_OPTIONS)
def _shade_aov_worker(worker, worker_count, shaded, lights, materials, settings, terms):
    """One worker's share of the AOV kernel: every worker_count-th block, from ``worker``."""
    shaded, lights, materials, settings = _unowned_inputs(shaded, lights, materials, settings)
    terms = unowned_fields(terms)
    K_amb, K_diff, K_spec, L_emi = materials.ambient, materials.diffuse, materials.specular, materials.emission
    L_amb, L_diff, L_spec = lights.ambient, lights.diffuse, lights.specular
    L_glob, opengl = settings.global_ambient, settings.opengl
    clamp, separate_specular = settings.clamp, settings.separate_specular
    point_count = shaded.material_ids.shape[0]
    block_count = (point_count + BLOCK_SIZE - 1) // BLOCK_SIZE
    scratch = np.empty(SCRATCH_ROWS * BLOCK_SIZE, np.float32)
    rows = np.empty(BLOCK_SIZE, np.int32)
    for block in range(worker, block_count, worker_count):
        start = block * BLOCK_SIZE
        count = min(BLOCK_SIZE, point_count - start)
        _gather_block(scratch, rows, start, count, shaded, materials, settings)
        # Here the ambient rows hold the primary sum and the specular rows the secondary.
        block_emission = terms.emission[3 * start:3 * (start + count)]
        block_global = terms.global_ambient[3 * start:3 * (start + count)]
        for i in range(count):
            row = rows[i]
            for c in range(3):
                block_emission[3 * i + c] = L_emi[row, c]
                block_global[3 * i + c] = L_glob[c] * K_amb[row, c]
                scratch[_AMBIENT_R + c * BLOCK_SIZE + i] = block_emission[3 * i + c] + block_global[3 * i + c]
                scratch[_SPECULAR_R + c * BLOCK_SIZE + i] = _f32(0.0)
        for k in range(lights.kind.shape[0]):
            _light_factor_rows(scratch, count, lights, k, opengl)
            first = k * point_count + start
            block_spot = terms.spot[first:first + count]
            block_attenuation = terms.attenuation[first:first + count]
            block_ambient = terms.ambient[3 * first:3 * (first + count)]
            block_diffuse = terms.diffuse[3 * first:3 * (first + count)]
            block_specular = terms.specular[3 * first:3 * (first + count)]
            for i in range(count):
                row = rows[i]
                C_spot, d = scratch[_C_SPOT + i], scratch[_D + i]
                weight = C_spot * d
                ambient_weight = weight if opengl else C_spot
                block_spot[i] = C_spot
                block_attenuation[i] = d
                for c in range(3):
                    # The reference's LightTerms.weighted_ambient, _diffuse and _specular.
                    I_amb = K_amb[row, c] * L_amb[k, c]
                    I_diff = scratch[_N_DOT_L + i] * K_diff[row, c] * L_diff[k, c]
                    I_spec = scratch[_SPECULAR_FACTOR + i] * K_spec[row, c] * L_spec[k, c]
                    block_ambient[3 * i + c] = ambient_weight * I_amb
                    block_diffuse[3 * i + c] = weight * I_diff
                    block_specular[3 * i + c] = weight * I_spec
                    scratch[_AMBIENT_R + c * BLOCK_SIZE + i] += ambient_weight * I_amb + weight * I_diff
                    scratch[_SPECULAR_R + c * BLOCK_SIZE + i] += weight * I_spec
        block_beauty = terms.beauty[3 * start:3 * (start + count)]
        for i in range(count):
            for c in range(3):
                offset = c * BLOCK_SIZE + i
                block_beauty[3 * i + c] = _total(scratch[_AMBIENT_R + offset], scratch[_SPECULAR_R + offset],
                                                 clamp, separate_specular)


# --- entry points ---------------------------------------------------------------------

def _block_count(point_count: int) -> int:
    return (point_count + BLOCK_SIZE - 1) // BLOCK_SIZE


def _readonly(value, dtype, shape=None) -> np.ndarray:
    """A C-contiguous, read-only array of ``dtype`` (copied only when it must be).

    Every input reaches the kernels read-only, so that numba compiles (and caches) one
    signature whether or not the caller's arrays happen to be writable.
    """
    array = np.asarray(value, dtype)
    if shape is not None and array.shape != shape:
        array = np.broadcast_to(array, shape)
    array = np.ascontiguousarray(array)
    view = array.view()
    view.flags.writeable = False
    return view


def _readonly_columns(table, columns):
    """The ``columns`` (a NamedTuple class) of a table, each a read-only contiguous array (see _readonly)."""
    return columns(*(_readonly(getattr(table, name), getattr(table, name).dtype) for name in columns._fields))


def kernel_settings(settings: ShadingSettings) -> KernelSettings:
    """The settings bundle the kernels take: the defaults resolved, V unit, vectors float32."""
    viewer_direction = np.zeros(3)
    if not settings.local_viewer:
        viewer_direction = np.asarray(settings.viewer_direction, np.float64)
        length = np.linalg.norm(viewer_direction)
        viewer_direction = viewer_direction / length if length > 0 else viewer_direction
    return KernelSettings(
        local_viewer=bool(settings.local_viewer), viewer_direction=_readonly(viewer_direction, np.float32, (3,)),
        two_sided=bool(settings.two_sided), opengl=settings.convention == "opengl", clamp=settings.clamps,
        separate_specular=bool(settings.separate_specular),
        global_ambient=_readonly(settings.global_ambient, np.float32, (3,)))


def _shaded_points(points, normals, material_ids, back_facing, eye, materials: MaterialTable,
                   max_material_id=None) -> ShadedPoints:
    """The points bundle, checked against the material table."""
    points = _readonly(points, np.float32).reshape(-1, 3)
    count = len(points)
    normals = _readonly(normals, np.float32, (count, 3))
    material_ids = _readonly(np.zeros(count, np.int32) if material_ids is None else material_ids,
                             np.int32).reshape(-1)
    if len(material_ids) != count:
        raise ValueError(f"material_ids has {len(material_ids)} entries for {count} points")
    if max_material_id is None and count:
        max_material_id = int(material_ids.max())
        if material_ids.min() < 0:
            raise ValueError("material_ids must be >= 0")
    if count and max_material_id >= materials.material_count:
        raise ValueError(f"material id {max_material_id} is not in a table of {materials.material_count} materials")
    has_back_facing = back_facing is not None
    back_facing = _readonly(back_facing if has_back_facing else np.zeros(1), np.bool_).reshape(-1)
    if has_back_facing and len(back_facing) != count:
        raise ValueError(f"back_facing has {len(back_facing)} entries for {count} points")
    return ShadedPoints(points=points.reshape(-1), normals=normals.reshape(-1), material_ids=material_ids,
                        back_facing=back_facing, has_back_facing=has_back_facing,
                        eye=_readonly(eye, np.float32, (3,)))


def _kernel_inputs(points, normals, material_ids, back_facing, eye, lights: LightTable, materials: MaterialTable,
                   settings: ShadingSettings, max_material_id=None):
    """(ShadedPoints, ShadedLights, ShadedMaterials, KernelSettings), every array read-only and
    contiguous, the highlight model resolved with ``settings.specular``."""
    shaded = _shaded_points(points, normals, material_ids, back_facing, eye, materials, max_material_id)
    return (shaded, _readonly_columns(lights, ShadedLights),
            _readonly_columns(materials.with_specular(settings.specular), ShadedMaterials),
            kernel_settings(settings))


def shade_points(points, normals, material_ids, back_facing, eye, lights: LightTable,
                 materials: MaterialTable, settings: ShadingSettings = ShadingSettings(), *,
                 out: Optional[np.ndarray] = None, max_material_id: Optional[int] = None) -> np.ndarray:
    """Shade points with the local illumination model, fused and compiled.

    I_tot = L_glob ⊗ K_amb + L_emi + Σ_k C_spot^k { I_amb^k + d^k (I_diff^k + I_spec^k) },
    exactly as :func:`inei.shading.reference.shade` with the same settings.

    Parameters
    ----------
    points : (N, 3) float32
        World-space positions.
    normals : (N, 3) float32
        Surface normals N (normalised here; zero stays zero).
    material_ids : (N,) int32 or None
        Index into ``materials`` per point (``None``: all 0).
    back_facing : (N,) bool or None
        Which points are seen from behind (used under two-sided lighting); ``None`` takes N·V < 0.
    eye : (3,) float
        Eye position; V = normalize(eye − point) when ``settings.local_viewer``.
    lights : LightTable
    materials : MaterialTable
    settings : ShadingSettings
    out : (N, 3) float32, optional
        Where to write the result.
    max_material_id : int, optional
        ``material_ids.max()`` if known (saves a pass over the ids).

    Returns
    -------
    (N, 3) float32
        Linear RGB.
    """
    shaded, lights, materials, switches = _kernel_inputs(points, normals, material_ids, back_facing, eye, lights,
                                                         materials, settings, max_material_id)
    count = len(shaded.material_ids)
    if out is None:
        out = np.empty((count, 3), np.float32)
    elif out.shape != (count, 3) or out.dtype != np.float32 or not out.flags.c_contiguous:
        raise ValueError(f"out must be a contiguous ({count}, 3) float32 array")
    run_workers(_shade_worker, _block_count(count), *_shade_arguments(shaded, lights, materials, switches, out),
                scratch=_block_scratch)
    return out


class BlockScratch(NamedTuple):
    """A shading worker's own memory: a block's scratch rows, and its points' material rows."""
    values: np.ndarray     # (SCRATCH_ROWS × BLOCK_SIZE,) float32
    rows: np.ndarray       # (BLOCK_SIZE,) int32


def _block_scratch() -> BlockScratch:
    return BlockScratch(np.empty(SCRATCH_ROWS * BLOCK_SIZE, np.float32), np.empty(BLOCK_SIZE, np.int32))


def _shade_arguments(shaded: ShadedPoints, lights: ShadedLights, materials: ShadedMaterials,
                     switches: KernelSettings, out: np.ndarray) -> tuple:
    """The shading worker's arguments after (w, W); the last one compiles the spot factor in or out."""
    return shaded, lights, materials, switches, out.reshape(-1), True if np.any(lights.kind == SPOT) else None


def compile_shading_aside(lights: LightTable, materials: MaterialTable, settings: ShadingSettings) -> None:
    """On an empty cache, start compiling the shading kernel for these tables in another process.

    :func:`shade_points` waits for it before its first call (in :func:`~inei.workers.run_workers`).
    The kernel's types do not depend on the points, so none are needed here.
    """
    no_points = np.empty((0, 3), np.float32)
    inputs = _kernel_inputs(no_points, no_points, np.empty(0, np.int32), np.empty(0, np.bool_), np.zeros(3), lights,
                            materials, settings)
    compile_aside((_shade_worker, (np.int64(0), 1, *_shade_arguments(*inputs, no_points), _block_scratch())))


def shade_gbuffer(gbuffer: GBuffer, eye, lights: LightTable, materials: MaterialTable,
                  settings: ShadingSettings = ShadingSettings(), *, out: Optional[np.ndarray] = None) -> np.ndarray:
    """Re-shade cached visibility: :func:`shade_points` on a :class:`GBuffer`, (P, 3) float32."""
    return shade_points(gbuffer.points, gbuffer.normals, gbuffer.material_ids, gbuffer.back_facing, eye,
                        lights, materials, settings, out=out, max_material_id=gbuffer.max_material_id)


def shade_points_with_aovs(points, normals, material_ids, back_facing, eye, lights: LightTable,
                           materials: MaterialTable, settings: ShadingSettings = ShadingSettings()) -> ShadingAOVs:
    """Shade points and keep every term (a slower kernel than :func:`shade_points`).

    Same arguments as :func:`shade_points`. The terms are those of
    :func:`inei.shading.reference.terms`: ``emission + global_ambient + Σ_k (ambient[k] +
    diffuse[k] + specular[k])`` is the unclamped beauty within float32 rounding.

    Returns
    -------
    ShadingAOVs
        beauty, emission, global_ambient (N, 3); ambient, diffuse, specular (K, N, 3);
        spot, attenuation (K, N); all float32.
    """
    shaded, lights, materials, switches = _kernel_inputs(points, normals, material_ids, back_facing, eye, lights,
                                                         materials, settings)
    count, light_count = len(shaded.material_ids), len(lights.kind)
    aovs = ShadingAOVs(
        beauty=np.empty((count, 3), np.float32), emission=np.empty((count, 3), np.float32),
        global_ambient=np.empty((count, 3), np.float32),
        ambient=np.empty((light_count, count, 3), np.float32), diffuse=np.empty((light_count, count, 3), np.float32),
        specular=np.empty((light_count, count, 3), np.float32),
        spot=np.empty((light_count, count), np.float32), attenuation=np.empty((light_count, count), np.float32))
    terms = TermBuffers(*(getattr(aovs, name).reshape(-1) for name in TermBuffers._fields))
    run_workers(_shade_aov_worker, _block_count(count), shaded, lights, materials, switches, terms)
    return aovs
