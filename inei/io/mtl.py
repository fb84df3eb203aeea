"""Wavefront MTL material libraries -> :class:`inei.materials.Material`.

The MTL colours map one-to-one onto the lecture's material:

=========  ==================================  =====================================
MTL        Material                            notes
=========  ==================================  =====================================
``Ka``     ``ambient`` (K_amb)                 ``Ka r [g b]``; one value means grey
``Kd``     ``diffuse`` (K_diff)
``Ks``     ``specular`` (K_spec)
``Ns``     ``shininess`` (K_shi)
``Ke``     ``emission`` (L_emi)
``Ni``     ``ior``                             ``Ni 0`` (exporters' "unset") means 1
``Tf``     ``transmission`` under illum 4/6/7/9  ``Kt`` is read as a synonym of ``Tf``
``d``      recorded as ``dissolve``            ``Tr`` = 1 - ``d``; ``d`` wins if both
=========  ==================================  =====================================

``illum`` selects the terms (the MTL specification's list, read for our two renderers):

* 0 "colour on, ambient off": a constant colour, so ``emission = Kd`` and ambient,
  diffuse and specular are 0. The path tracer therefore sees an emitter.
* 1 "colour and ambient on": ``specular = 0`` (no highlight).
* 2 "highlight on": as written, with the Blinn-Phong highlight
  (``specular_model = "blinn"``, the model the MTL specification writes); so do 3-10.
* 3 and 8 "reflection on": ``mirror = Ks``. 5 "Fresnel reflection, ray trace on" is a
  mirror too (the specification gives it no transparency).
* 4, 6, 7, 9 "transparency": glass. ``transmission = Tf`` if given, else ``1 - d`` when
  ``d < 1``, else 1; ``ior = Ni`` (``GLASS_IOR`` when ``Ni`` is absent). ``mirror`` stays 0:
  the dielectric's Fresnel reflection comes from ``ior``.
* 10 "casts shadows onto invisible surfaces" is read as 2; no ``illum`` keeps the values
  as written and lets the render choose the highlight model.

Statements that are absent keep :class:`Material`'s defaults. Negative numbers are an
:class:`~inei.errors.InputError` naming the file, line and statement. Texture maps
(``map_Kd``, ``bump``, ``refl``, ... with options such as ``-bm 3`` or ``-o 0.1 0 0``)
are parsed and kept in :attr:`MtlRecord.textures`. Read with a
:class:`~inei.io.textures.TextureCache`, these become the material's textures
(:class:`~inei.materials.MaterialTextures`, the images decoded once):

=============================  ===============  ======================================
MTL                            slot             decoded as; options used
=============================  ===============  ======================================
``map_Ka``                     ``ambient``      sRGB colour
``map_Kd``                     ``diffuse``      sRGB colour
``map_Ks``                     ``specular``     sRGB colour
``map_Ke``                     ``emission``     sRGB colour
``map_Ns``                     ``shininess``    linear scalar (R, or ``-imfchan``)
``map_d``                      ``alpha``        linear scalar (A if the image has it, else R)
``norm``                       ``normal``       linear tangent-space normals, ``-bm`` its xy scale
``bump``, ``map_bump``         ``bump``         linear heights (R, or ``-imfchan``), ``-bm`` their scale
=============================  ===============  ======================================

``-clamp on`` clamps to the edge (else the texture repeats), ``-colorspace`` overrides the
colour space. ``-o``, ``-s``, ``-t``, ``-mm``, ``-texres``, ``-blendu``/``-blendv``,
``-boost``, ``-cc`` and the other maps (``disp``, ``decal``, ``refl``) are not used. A
texture file that cannot be found or decoded is an InputError naming the MTL file and the
statement's line (a warning, and the texture is dropped, when the cache is not ``strict``).
Statements that are read but change nothing (the other maps, the PBR extension's
``Pr``/``Pm``/..., ``Tf`` or ``d`` outside a glass, vendor extensions) are named in one
warning per file (:func:`unused_keywords`).
"""
from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field, replace
from os import PathLike
from pathlib import Path
from typing import Optional

from ..errors import InputError, InputWarning
from .inputs import MTL_FILE_MAX_BYTES, quoted, read_input_bytes, resolve_inside
from ..materials import Material, MaterialTextures, TextureRef
from ..vecmath import RGB
from ._text import decode_text, logical_lines, parse_float, parse_floats, strip_comment
from .textures import TextureCache

GLASS_IOR = 1.5
"""Index of refraction of a transparent illum (4, 6, 7, 9) material without ``Ni``."""

COLOUR_KEYWORDS = {"ka": "Ka", "kd": "Kd", "ks": "Ks", "ke": "Ke", "tf": "Tf", "kt": "Kt"}
SCALAR_KEYWORDS = {"ns": "Ns", "ni": "Ni", "d": "d", "tr": "Tr", "sharpness": "sharpness",
                   "pr": "Pr", "pm": "Pm", "ps": "Ps", "pc": "Pc", "pcr": "Pcr",
                   "aniso": "aniso", "anisor": "anisor"}
UNIT_INTERVAL = ("d", "Tr")
TEXTURE_KEYWORDS = ("bump", "disp", "decal", "refl", "norm")  # besides every map_*
TEXTURE_OPTION_ARGUMENTS = {  # option: (fewest, most) arguments
    "-blendu": (1, 1), "-blendv": (1, 1), "-bm": (1, 1), "-boost": (1, 1), "-cc": (1, 1),
    "-clamp": (1, 1), "-imfchan": (1, 1), "-mm": (2, 2), "-o": (1, 3), "-s": (1, 3), "-t": (1, 3),
    "-texres": (1, 1), "-type": (1, 1), "-colorspace": (1, 1),
}
ILLUM_MAX = 10
MAX_KEYWORDS_NAMED = 5     # unused keywords a warning names before "..."
ILLUM_COLOUR_ONLY = 0
ILLUM_NO_HIGHLIGHT = 1
ILLUM_MIRRORS = (3, 5, 8)
ILLUM_GLASSES = (4, 6, 7, 9)
ILLUM_HIGHLIGHT_MODEL = "blinn"
USED_KEYWORDS = ("Ka", "Kd", "Ks", "Ke", "Ns", "Ni")        # by every material (see _material)
FILTER_KEYWORDS = ("Tf", "Kt")                               # a glass's filter: meaningless on an opaque illum
# Texture keyword -> (slot of MaterialTextures, colour space); the other maps are not used.
TEXTURE_SLOTS = {
    "map_ka": ("ambient", "srgb"), "map_kd": ("diffuse", "srgb"), "map_ks": ("specular", "srgb"),
    "map_ke": ("emission", "srgb"), "map_ns": ("shininess", "linear"), "map_d": ("alpha", "linear"),
    "norm": ("normal", "linear"), "map_bump": ("bump", "linear"), "bump": ("bump", "linear"),
}


class UnusedMtlWarning(InputWarning):
    """MTL statements that are read but do not change the material."""


@dataclass(frozen=True)
class TextureMap:
    """One texture statement: its file and options (recorded, not used by the renderers).

    Attributes
    ----------
    filename : str
        The name as written (may contain spaces and Windows backslashes).
    path : Path
        ``filename`` relative to the MTL file's folder, backslashes read as separators.
    options : dict of str to tuple of str
        Options as written, e.g. ``{"-bm": ("3",), "-o": ("0.1", "0", "0")}``.
    line : int
        Line of the statement.
    """

    filename: str
    path: Path
    options: dict = field(default_factory=dict)
    line: int = 0


@dataclass
class MtlRecord:
    """One ``newmtl`` block: the material and what it was made from.

    Attributes
    ----------
    name : str
        Material name, blanks collapsed to single spaces (may be empty).
    material : Material
        The mapped material (see the module docstring).
    illum : int or None
        The illumination model, if given.
    dissolve : float
        ``d`` (opacity), or ``1 - Tr``; 1 when neither is given.
    values : dict of str to tuple of float
        Every numeric statement as written, keyed by its usual spelling (``"Kd"``, ``"Pr"``).
    textures : dict of str to TextureMap
        Texture statements keyed by the lower-case keyword (``"map_kd"``, ``"map_bump"``, ``"bump"``).
    file : str
        The MTL file.
    line : int
        Line of the ``newmtl`` statement.
    """

    name: str
    material: Material
    illum: Optional[int] = None
    dissolve: float = 1.0
    values: dict = field(default_factory=dict)
    textures: dict = field(default_factory=dict)
    file: str = ""
    line: int = 0


def material_name(text: str) -> str:
    """A material name as OBJ and MTL files both spell it: blanks collapsed, ends stripped."""
    return " ".join(text.split())


def _colour(keyword: str, tokens: list[str], file, where: str) -> Optional[RGB]:
    """``K r [g b]``; ``spectral`` and ``xyz`` forms are skipped with a warning."""
    if tokens and tokens[0].lower() in ("spectral", "xyz"):
        warnings.warn(f"{file}: {where}: {keyword} {tokens[0].lower()} colours are not supported; ignored",
                      stacklevel=4)
        return None
    if len(tokens) not in (1, 3):
        raise InputError(file, where, f"{keyword} needs 1 or 3 numbers, got {len(tokens)}")
    values = parse_floats(tokens, file, where, keyword)
    if len(values) == 1:
        values = values * 3
    return (values[0], values[1], values[2])


def _texture(keyword: str, line: str, file, where: str, base_dir: Path, root=None) -> Optional[TextureMap]:
    """``map_Kd [-option args ...] file name.png [-option args ...]``.

    Options may come before or after the name; the name is what is left, and may contain
    blanks (``texture 01.png``).
    """
    spans = [(m.group(), m.start(), m.end()) for m in re.finditer(r"\S+", line)][1:]  # drop the keyword
    options, name_spans = {}, []
    position = 0
    while position < len(spans):
        option = spans[position][0].lower()
        if option not in TEXTURE_OPTION_ARGUMENTS:
            name_spans.append(spans[position])
            position += 1
            continue
        fewest, most = TEXTURE_OPTION_ARGUMENTS[option]
        arguments = []
        position += 1
        while len(arguments) < most and position < len(spans):
            token = spans[position][0]
            if len(arguments) >= fewest:  # optional arguments are numbers
                try:
                    parse_float(token, file, where, option)
                except InputError:
                    break
            arguments.append(token)
            position += 1
        if len(arguments) < fewest:
            raise InputError(file, where, f"{quoted(keyword)} option {option} needs {fewest} argument(s)")
        options[option] = tuple(arguments)
    if not name_spans:
        warnings.warn(f"{file}: {where}: {quoted(keyword)} names no file; ignored", stacklevel=4)
        return None
    filename = line[name_spans[0][1]:name_spans[-1][2]]
    path = base_dir / filename.replace("\\", "/")
    resolve_inside(root, path, file, where, written=filename)
    return TextureMap(filename, path, options)


def _material(name: str, values: dict, illum: Optional[int]) -> Material:
    """Map the statements of one ``newmtl`` block onto a Material (module docstring)."""
    parameters = {"name": name}
    for keyword, attribute in (("Ka", "ambient"), ("Kd", "diffuse"), ("Ks", "specular"), ("Ke", "emission")):
        if keyword in values:
            parameters[attribute] = values[keyword]
    if "Ns" in values:
        parameters["shininess"] = values["Ns"][0]
    if "Ni" in values and values["Ni"][0] > 0:
        parameters["ior"] = values["Ni"][0]

    if illum is None:
        return Material(**parameters)
    if illum == ILLUM_COLOUR_ONLY:
        parameters["emission"] = values.get("Kd", Material().diffuse)
        parameters.update(ambient=0.0, diffuse=0.0, specular=0.0)
        return Material(**parameters)
    if illum == ILLUM_NO_HIGHLIGHT:
        parameters["specular"] = 0.0
        return Material(**parameters)
    parameters["specular_model"] = ILLUM_HIGHLIGHT_MODEL
    if illum in ILLUM_MIRRORS:
        parameters["mirror"] = values.get("Ks", Material().specular)
    if illum in ILLUM_GLASSES:
        filter_ = values.get("Tf", values.get("Kt"))
        dissolve = _dissolve(values)
        if filter_ is not None:
            parameters["transmission"] = filter_
        else:
            parameters["transmission"] = 1.0 - dissolve if dissolve < 1 else 1.0
        parameters.setdefault("ior", GLASS_IOR)
    return Material(**parameters)


def unused_keywords(record: "MtlRecord") -> list[str]:
    """The statements of one record that :func:`_material` does not use, in their usual spelling.

    Outside a glass, ``d`` and ``Tr`` count only when they ask for transparency (exporters write
    ``d 1`` and ``Tr 0`` on every opaque material), and the filter ``Tf`` never does.
    """
    used = set(USED_KEYWORDS) | set(FILTER_KEYWORDS)
    if record.illum in ILLUM_GLASSES or _dissolve({k: v for k, v in record.values.items() if k in ("d", "Tr")}) == 1:
        used |= {"d", "Tr"}
    unused = [key for key in record.values if key not in used]
    return unused + [key for key in record.textures if key not in TEXTURE_SLOTS]


def _dissolve(values: dict) -> float:
    if "d" in values:
        return values["d"][0]
    if "Tr" in values:
        return 1.0 - values["Tr"][0]
    return 1.0


def parse_mtl(text: str, file: str | PathLike = "<mtl>", base_dir: str | PathLike = ".",
              root=None) -> dict[str, MtlRecord]:
    """Parse MTL text into records by material name (a later duplicate replaces, with a warning).

    Parameters
    ----------
    text : str
        The library, already decoded.
    file : path-like
        Named in errors and warnings.
    base_dir : path-like
        Folder that texture file names are relative to.
    root : path-like, optional
        Texture files must resolve inside this folder (:func:`~inei.io.inputs.resolve_inside`).

    Text that is not a material library (no ``newmtl`` before other statements) is
    ignored with a warning that quotes none of it.
    """
    base_dir = Path(base_dir)
    records: dict[str, MtlRecord] = {}
    current = None  # (name, line, values, textures, illum)
    ignored: set[str] = set()

    def finish():
        if current is None:
            return
        name, line, values, textures, illum = current
        if name in records:
            warnings.warn(f"{file}: line {line}: material {quoted(name)} defined again; the later one is used",
                          stacklevel=3)
        try:
            material = _material(name, values, illum)
        except ValueError as error:  # Material's own checks
            raise InputError(file, f"line {line}", f"material {quoted(name)}: {error}") from None
        records[name] = MtlRecord(name, material, illum, _dissolve(values), values, textures, str(file), line)

    skipped = []  # lines of statements before the first newmtl
    for number, raw in logical_lines(text):
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        keyword, rest = (stripped.split(None, 1) + [""])[:2]
        lower = keyword.lower()
        where = f"line {number}"
        if lower == "newmtl":
            finish()
            current = (material_name(rest), number, {}, {}, None)
            continue
        if current is None:  # nothing quoted: the file may not be a material library at all
            skipped.append(number)
            continue
        values, textures = current[2], current[3]
        if lower.startswith("map_") or lower in TEXTURE_KEYWORDS:
            texture = _texture(keyword, stripped, file, where, base_dir, root)
            if texture is not None:
                textures[lower] = replace(texture, line=number)
            continue
        tokens = strip_comment(rest).split()
        if lower in COLOUR_KEYWORDS:
            spelling = COLOUR_KEYWORDS[lower]
            colour = _colour(spelling, tokens, file, where)
            if colour is None:
                continue
            if min(colour) < 0:
                raise InputError(file, where, f"{spelling} must not be negative")
            values[spelling] = colour
        elif lower in SCALAR_KEYWORDS:
            spelling = SCALAR_KEYWORDS[lower]
            if len(tokens) != 1:
                raise InputError(file, where, f"{spelling} needs one number, got {len(tokens)}")
            value = parse_float(tokens[0], file, where, spelling)
            if value < 0:
                raise InputError(file, where, f"{spelling} must not be negative, got {value:g}")
            if spelling in UNIT_INTERVAL and value > 1:
                raise InputError(file, where, f"{spelling} must lie in [0, 1], got {value:g}")
            values[spelling] = (value,)
        elif lower == "illum":
            if len(tokens) != 1 or not re.fullmatch(r"[+-]?\d+", tokens[0]):
                raise InputError(file, where, f"illum needs one whole number, got {len(tokens)} token(s) "
                                             f"starting {quoted(tokens[0]) if tokens else 'nothing'}")
            illum = int(tokens[0]) if len(tokens[0]) <= len(str(ILLUM_MAX)) + 1 else ILLUM_MAX + 1
            if illum < 0:
                raise InputError(file, where, f"illum must not be negative, got {illum}")
            if illum > ILLUM_MAX:
                warnings.warn(f"{file}: {where}: illum {illum} is not in the MTL specification; read as 2",
                              stacklevel=2)
                illum = 2
            current = current[:4] + (illum,)
        else:
            ignored.add(keyword)  # other statements (vendor extensions) are ignored
    finish()
    if skipped:
        what = "not a material library (no newmtl)" if not records else f"{len(skipped)} statement(s) before any newmtl"
        warnings.warn(f"{file}: line {skipped[0]}: {what}; ignored", InputWarning, stacklevel=2)
    # Known keywords are named; other statements (vendor extensions) only counted, never quoted.
    unused = sorted({key for record in records.values() for key in unused_keywords(record)})
    others = len(ignored) if records else 0
    if unused or others:
        named = (unused[:MAX_KEYWORDS_NAMED] + (["..."] if len(unused) > MAX_KEYWORDS_NAMED else [])
                 + ([f"{others} other statement(s)"] if others else []))
        warnings.warn(f"{file}: {', '.join(named)}: parsed but not used by the renderers (ignored)", UnusedMtlWarning,
                      stacklevel=2)
    return records


IMFCHAN_CHANNELS = {"r": 0, "g": 1, "b": 2, "m": 3}  # "l" (luminance) and "z" keep the slot's default
COLOUR_SPACE_OPTION = {"srgb": "srgb", "linear": "linear"}


def _texture_ref(keyword: str, texture: TextureMap, colour_space: str, cache: TextureCache, file) -> TextureRef:
    """One texture statement as a TextureRef, its image decoded (through ``cache``)."""
    where = f"line {texture.line}"
    options = {name: tuple(value.lower() for value in values) for name, values in texture.options.items()}
    colour_space = COLOUR_SPACE_OPTION.get(options.get("-colorspace", ("",))[0], colour_space)
    wrap = "clamp_to_edge" if options.get("-clamp", ("off",))[0] == "on" else "repeat"
    scale = 1.0
    if "-bm" in options:
        scale = parse_float(texture.options["-bm"][0], file, where, "-bm")
    channel = IMFCHAN_CHANNELS.get(options.get("-imfchan", ("",))[0])
    try:
        image = cache.texture(texture.path, colour_space, file, where)
    except InputError as error:
        raise InputError(file, where, f"{keyword} {quoted(texture.filename, keep_end=True)}: {error.problem}") from None
    return TextureRef(str(texture.path), wrap_s=wrap, wrap_t=wrap, colour_space=colour_space, scale=scale,
                      channel=channel, image=image)


def material_textures(record: MtlRecord, cache: TextureCache) -> MaterialTextures:
    """The textures of one record (the module docstring's table), decoded through ``cache``.

    A texture that cannot be read is an InputError naming the MTL file and line, or, when
    the cache is not ``strict``, a warning (and no texture in that slot).
    """
    slots = {}
    for keyword, texture in record.textures.items():
        if keyword not in TEXTURE_SLOTS:
            continue
        slot, colour_space = TEXTURE_SLOTS[keyword]
        if slot in slots:
            continue  # map_bump and bump: the first written wins
        try:
            slots[slot] = _texture_ref(keyword, texture, colour_space, cache, record.file)
        except InputError as error:
            if cache.strict:
                raise
            warnings.warn(f"{error}; the texture is not used", InputWarning, stacklevel=3)
    return MaterialTextures(**slots)


def read_mtl(path: str | PathLike, textures: Optional[TextureCache] = None, root=None) -> dict[str, MtlRecord]:
    """Read an MTL file (see :func:`parse_mtl`); texture names resolve beside it (inside ``root``).

    With ``textures`` (a cache of decoded images), each material gets its textures
    (:func:`material_textures`).
    """
    path = Path(path)
    data = read_input_bytes(path, "mtllib", max_bytes=MTL_FILE_MAX_BYTES)
    records = parse_mtl(decode_text(data, path), path, path.parent, root)
    if textures is not None:
        for record in records.values():
            found = material_textures(record, textures)
            if found:
                record.material = record.material.with_(textures=found)
    return records
