"""Hypothesis strategies for hostile and careless input: each draws a :class:`~tests.fuzz.oracle.Case`.

Four categories, as in issue 13's table:

* :func:`generated_scenes`: scene files drawn from the schema (``inei.scene.schema``'s pydantic
  models walked field by field), mostly plausible values with hostile ones mixed in;
* :func:`mutated_examples`: ``examples/*.toml`` shrunk to 8x8 pixels and one sample, then one
  to three mutations (a value replaced, a key removed or added, the text cut or prefixed);
* :func:`mutated_meshes`: small OBJ, MTL, PLY, HDR and EXR files of the shared assets, read in
  place, mutated (a token, a header count, bytes) and written to the case folder;
* :func:`resource_abuse`: command-line values, output paths, special scene files and API overrides.

Every mutation is described in words, so a case's ``description`` is its reproduction.
"""
from __future__ import annotations

import json
import math
import re
import tomllib
import typing
from functools import lru_cache
from pathlib import Path

from hypothesis import strategies as st
from pydantic import BaseModel

from inei.scene import schema

from tests.fuzz.oracle import SECRET_FILE, Case
from tests.paths import ASSETS, EXAMPLES

TINY = {"resolution": [8, 8], "spp": 1, "max_depth": 3}  # every base scene renders in milliseconds
OUTPUT = "out.npy"                                        # float pixels, so finiteness can be checked
SCENE = "scene.toml"

# Values a hostile or careless user writes.
HOSTILE_FLOATS = [0.0, -0.0, -1.0, 1e-300, -1e-300, 1e300, 1e308, -1e308, math.inf, -math.inf, math.nan,
                  1e-7, 1e7, 2.5]
# Every large one is large enough that the memory budget or a stated bound must refuse it, so that
# no case is merely a slow but valid render.
HOSTILE_INTS = [0, -1, 1, 2, 10**7, 10**9, 2**31, 2**53 + 1, 2**63 - 1, 2**63, 2**64, -2**63, 10**30]
HOSTILE_STRINGS = ["", "x" * 5000, "../../../../etc/passwd", "/dev/zero", "\u0000", "ñ" * 3, "nan", "none",
                   f"../{SECRET_FILE}"]
NESTING_DEPTH = 5000


class Raw(str):
    """TOML text written as it is (deep nesting, which no Python value should be built for)."""


HOSTILE_STRUCTURES = [Raw("[" * NESTING_DEPTH + "]" * NESTING_DEPTH), Raw("{a=" * 1500 + "1" + "}" * 1500),
                      [], {}, [0.0] * 20000, [[1, 2, 3]] * 3, True]


def hostile_values():
    return st.sampled_from(HOSTILE_FLOATS + HOSTILE_INTS + HOSTILE_STRINGS + HOSTILE_STRUCTURES)


# TOML text from nested dicts (the standard library reads TOML but does not write it).

def _key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def _value(value) -> str:
    if isinstance(value, Raw):
        return str(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"no TOML for {value!r}")


def to_toml(data: dict, prefix: str = "") -> str:
    """TOML text for ``data``: scalars first, then tables and arrays of tables."""
    lines, tables = [], []
    for key, value in data.items():
        is_table = isinstance(value, dict) and not isinstance(value, Raw) and value
        is_table_array = (isinstance(value, list) and value and all(isinstance(v, dict) and v for v in value))
        if is_table or is_table_array:
            tables.append((key, value))
        else:
            lines.append(f"{_key(key)} = {_value(value)}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for key, value in tables:
        name = f"{prefix}{_key(key)}"
        if isinstance(value, dict):
            text += f"\n[{name}]\n" + to_toml(value, name + ".")
        else:
            for item in value:
                text += f"\n[[{name}]]\n" + to_toml(item, name + ".")
    return text


def render_args(scene: str = SCENE, output: str = OUTPUT, *extra: str) -> list[str]:
    return ["render", scene, "-o", output, *extra]


# 1. Scenes drawn from the schema.

MESH_FILES = [ASSETS / "tinyobjloader/models/cube.obj", ASSETS / "assimp/test/models/PLY/cube.ply",
              ASSETS / "mitsuba-tutorials/scenes/meshes/cbox_smallbox.obj"]
ENVMAP_FILE = ASSETS / "gltf-render-fidelity/public/env_maps/qwantani_afternoon_puresky_1k.hdr"

PLAUSIBLE_FLOATS = st.floats(-4, 4, allow_nan=False).map(lambda x: round(x, 3))
PLAUSIBLE_INTS = st.integers(0, 6)

# Fields whose plausible values are not just small numbers.
FIELD_STRATEGIES = {
    "resolution": st.just([8, 8]) | st.tuples(st.integers(1, 12), st.integers(1, 12)).map(list),
    "spp": st.integers(1, 2),
    "max_depth": st.integers(0, 4),
    "segments": st.integers(3, 16), "rings": st.integers(2, 12), "subdivisions": st.integers(1, 4),
    "fov": st.floats(5, 120).map(lambda x: round(x, 2)),
    "mesh": st.sampled_from([str(p) for p in MESH_FILES]),
    "path": st.just(str(ENVMAP_FILE)),
    "material": st.sampled_from(["a", "b"]),
    "back": st.sampled_from(["a", "b"]),
    "spot_cutoff": st.sampled_from([10.0, 45.0, 90.0, 180.0]),
    "ior": st.sampled_from([1.0, 1.5, 2.4]),
    "anisotropy": st.floats(-0.9, 0.9).map(lambda x: round(x, 2)),
    "albedo": st.floats(0, 1).map(lambda x: round(x, 2)),
}


def _annotation(annotation, name: str, hostile: float):
    """A strategy for one field's type: plausible values, and a hostile one with probability ``hostile``."""
    plausible = FIELD_STRATEGIES[name] if name in FIELD_STRATEGIES else _plausible(annotation, name, hostile)
    if hostile == 0:
        return plausible
    return st.floats(0, 1).flatmap(lambda p: hostile_values() if p < hostile else plausible)


def _plausible(annotation, name: str, hostile: float):
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if annotation is float:
        return PLAUSIBLE_FLOATS
    if annotation is int:
        return PLAUSIBLE_INTS
    if annotation is bool:
        return st.booleans()
    if annotation is str:
        return st.text(max_size=8)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return model_dicts(annotation, hostile)
    if origin is typing.Literal:
        return st.sampled_from(args)
    if origin is typing.Union:
        options = [a for a in args if a is not type(None)]
        return st.one_of([_plausible(a, name, hostile) for a in options])
    if origin is typing.Annotated:
        return _plausible(args[0], name, hostile)
    if origin is tuple:
        return st.tuples(*(_annotation(a, name, hostile / 3) for a in args)).map(list)
    if origin is list:
        return st.lists(_plausible(args[0], name, hostile), max_size=3)
    if origin is dict:
        return st.dictionaries(st.sampled_from(["a", "b"]), _plausible(args[1], name, hostile), max_size=2)
    raise TypeError(f"no strategy for {annotation!r}")


def model_dicts(model: type[BaseModel], hostile: float = 0.1):
    """Dicts for one pydantic model: its required fields always, any of the others."""
    required, optional = {}, {}
    for name, info in model.model_fields.items():
        strategy = _annotation(info.annotation, name, hostile if name != "type" else 0)
        (required if info.is_required() else optional)[name] = strategy
    return st.fixed_dictionaries(required, optional=optional)


def _named_materials(scene: dict) -> dict:
    """The scene with materials ``a`` and ``b``, which its objects name (unless the table was replaced)."""
    materials = scene.setdefault("materials", {})
    if isinstance(materials, dict):
        for name in ("a", "b"):
            materials.setdefault(name, {})
    return scene


@st.composite
def generated_scenes(draw, hostile: float = 0.1):
    """A scene file drawn from the schema, rendered at a few pixels."""
    scene = _named_materials(draw(model_dicts(schema.SceneSpec, hostile)))
    if isinstance(scene.setdefault("camera", {}), dict):
        scene["camera"].setdefault("resolution", [8, 8])
    text = to_toml(scene)
    shown = "\n".join(line if len(line) <= 160 else f"{line[:100]}…({len(line)} characters)"
                      for line in text.splitlines())
    description = f"a scene from the schema:\n{shown}"
    return Case("generated scenes", description, files={SCENE: text.encode("utf-8", "surrogatepass")}, args=render_args(),
                output=OUTPUT)


# 2. Mutations of the examples.

@lru_cache(maxsize=None)
def example_names() -> tuple[str, ...]:
    return tuple(sorted(p.name for p in EXAMPLES.glob("*.toml")))


def tiny_example(name: str) -> dict:
    """An example scene at 8x8 pixels, one sample, its file paths absolute."""
    data = tomllib.loads((EXAMPLES / name).read_text())
    data.setdefault("camera", {})["resolution"] = TINY["resolution"]
    render = data.setdefault("render", {})
    render["spp"] = TINY["spp"]
    if "max_depth" in render:
        render["max_depth"] = min(render["max_depth"], TINY["max_depth"])
    for item in data.get("objects", []) + data.get("lights", []):
        for key in ("mesh", "path"):
            if key in item:
                item[key] = str((EXAMPLES / item[key]).resolve())
    return data


def leaf_paths(data, prefix=()) -> list[tuple]:
    """Every path to a value in nested dicts and lists (tables too, so whole tables can be replaced)."""
    paths = []
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        paths.append(prefix + (key,))
        if isinstance(value, (dict, list)):
            paths.extend(leaf_paths(value, prefix + (key,)))
    return paths


def _show_path(path: tuple) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else p) for i, p in enumerate(path))


def _show_value(value) -> str:
    text = _value(value)
    return text if len(text) <= 60 else f"{text[:25]}…({len(text)} characters)"


class SetValue:
    def __init__(self, path, value):
        self.path, self.value = path, value

    def apply(self, data):
        target = data
        for part in self.path[:-1]:
            target = target[part]
        target[self.path[-1]] = self.value

    def __str__(self):
        return f"{_show_path(self.path)} = {_show_value(self.value)}"


class DeleteKey:
    def __init__(self, path):
        self.path = path

    def apply(self, data):
        target = data
        for part in self.path[:-1]:
            target = target[part]
        del target[self.path[-1]]

    def __str__(self):
        return f"del {_show_path(self.path)}"


class AddKey:
    def __init__(self, table, key, value):
        self.table, self.key, self.value = table, key, value

    def apply(self, data):
        target = data
        for part in self.table:
            target = target[part]
        if isinstance(target, dict):
            target[self.key] = self.value

    def __str__(self):
        return f"{_show_path(self.table + (self.key,))} = {_show_value(self.value)} (added)"


def _mutation(data):
    paths = leaf_paths(data)
    tables = [()] + [p for p in paths if isinstance(_get(data, p), dict)]
    known_keys = sorted({name for model in (schema.RenderSpec, schema.MaterialSpec, schema.ObjectSpec,
                                            schema.CameraSpec) for name in model.model_fields} | {"zoom"})
    return st.one_of(
        st.tuples(st.sampled_from(paths), hostile_values()).map(lambda pv: SetValue(*pv)),
        st.sampled_from(paths).map(DeleteKey),
        st.tuples(st.sampled_from(tables), st.sampled_from(known_keys), hostile_values()).map(lambda t: AddKey(*t)),
    )


def _get(data, path):
    for part in path:
        data = data[part]
    return data


TEXT_MUTATIONS = {
    "a UTF-8 byte-order mark first": lambda text, n: "\ufeff" + text,
    "cut after N characters": lambda text, n: text[:n % max(len(text), 1)],
    "a NUL byte at N": lambda text, n: text[:n % max(len(text), 1)] + "\0" + text[n % max(len(text), 1):],
    "the first table twice": lambda text, n: text + "\n" + text[text.find("["):],
}


def _with_mutations(name, mutations, text_mutation=None, n=0):
    import copy

    data = copy.deepcopy(tiny_example(name))
    applied = []
    for mutation in mutations:
        try:
            mutation.apply(data)
            applied.append(str(mutation))
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or replaced its path
    text = to_toml(data)
    if text_mutation is not None:
        text = TEXT_MUTATIONS[text_mutation](text, n)
        applied.append(text_mutation.replace("N", str(n % max(len(text), 1))))
    description = f"examples/{name} (8x8, spp 1) with " + "; ".join(applied or ["nothing changed"])
    case = Case("mutated examples", description, files={SCENE: text.encode("utf-8", "surrogatepass")},
                args=render_args(), output=OUTPUT)
    if len(mutations) + (text_mutation is not None) > 1:
        case.simpler = lambda: ([_with_mutations(name, [m]) for m in mutations]
                                + ([_with_mutations(name, [], text_mutation, n)] if text_mutation else []))
    return case


@st.composite
def mutated_examples(draw):
    """An example scene with one to three mutations."""
    name = draw(st.sampled_from(example_names()))
    data = tiny_example(name)
    mutations = draw(st.lists(_mutation(data), min_size=0, max_size=3))
    text_mutation = draw(st.none() | st.sampled_from(sorted(TEXT_MUTATIONS))) if len(mutations) < 3 else None
    if not mutations and text_mutation is None:
        mutations = [draw(_mutation(data))]
    return _with_mutations(name, mutations, text_mutation, draw(st.integers(0, 10**6)))


# 3. Mutations of the assets' meshes and maps.

MESH_BASES = {
    "obj": [ASSETS / "tinyobjloader/models/cube.obj", ASSETS / "common-3d-test-models/data/suzanne.obj",
            ASSETS / "mitsuba-tutorials/scenes/meshes/cbox_largebox.obj",
            ASSETS / "tinyobjloader/models/cornell_box.obj"],
    "mtl": [ASSETS / "tinyobjloader/models/cube.mtl", ASSETS / "tinyobjloader/models/cornell_box.mtl"],
    "ply": [ASSETS / "assimp/test/models/PLY/cube.ply", ASSETS / "assimp/test/models/PLY/cube_binary.ply",
            ASSETS / "trimesh/models/tet.ply", ASSETS / "assimp/test/models/PLY/cube_uv.ply"],
    "hdr": [ENVMAP_FILE],
    "exr": [ASSETS / "mitsuba-data/tests/bitmap/spot_0.exr"],
}
NUMBER_TOKEN = re.compile(rb"(?<![\w.])-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?(?![\w.])")
HOSTILE_TOKENS = [b"0", b"-1", b"1e308", b"-1e308", b"nan", b"inf", b"1e-300", b"4294967295", b"2147483648",
                  b"9223372036854775807", b"18446744073709551616", b"99999999999999999999999", b"-9223372036854775808",
                  b"x", b""]
INSERTED_LINES = {
    "obj": [b"f 1 2 99999999999999999999", b"f 1 2 -100", b"f 0 0 0", b"v nan inf 1", b"v 1e308 1e308 1e308",
            b"mtllib /etc/passwd", f"mtllib ../{SECRET_FILE}".encode(), b"mtllib ../../../../etc/hostname",
            b"usemtl " + b"x" * 200, b"f " + b" ".join(b"%d" % (i % 8 + 1) for i in range(3000)),
            b"f 1/1/1 2/99/2 3//3", b"\xff\xfe\x00garbage"],
    "mtl": [b"newmtl", b"Kd nan inf -1", b"Ns 1e308", b"Ni 1e-300", b"d 2", f"map_Kd ../{SECRET_FILE}".encode(),
            b"\xff\xfe\x00garbage", b"Kd " + b"1 " * 5000],
    "ply": [b"comment " + b"x" * 1000, b"element vertex 18446744073709551616", b"property list uint8 int32 junk",
            b"element face -1", b"property bogus x"],
}
PLY_HEADER_EDITS = [(rb"element vertex \d+", [b"element vertex 0", b"element vertex 999999999999",
                                               b"element vertex -5", b"element vertex 4294967296"]),
                    (rb"element face \d+", [b"element face 0", b"element face 2147483647", b"element face 9"]),
                    (rb"property float32", [b"property double", b"property uchar", b"property bogus"]),
                    (rb"property list uint8", [b"property list float", b"property list int64", b"property list"]),
                    (rb"format \S+", [b"format binary_big_endian 1.0", b"format ascii 1.0", b"format nonsense"])]
HDR_HEADER_EDITS = [(rb"-Y \d+ \+X \d+", [b"-Y 100000 +X 300000", b"-Y 0 +X 0", b"-Y -1 +X 8", b"+X 8 -Y 8",
                                          b"-Y 99999999999999999999 +X 1", b"-Y 512 +X 8"]),
                    (rb"FORMAT=\S+", [b"FORMAT=32-bit_rle_xyze", b"FORMAT=", b"FORMAT=" + b"x" * 500]),
                    (rb"#\?RADIANCE", [b"#?RGBE", b"#?NOPE", b""])]


def _fresh_asset(path: Path) -> bytes:
    return path.read_bytes()


class TokenEdit:
    def __init__(self, index, token):
        self.index, self.token = index, token

    def apply(self, data: bytes) -> bytes:
        matches = list(NUMBER_TOKEN.finditer(data[:200_000]))
        if not matches:
            return data
        match = matches[self.index % len(matches)]
        return data[:match.start()] + self.token + data[match.end():]

    def __str__(self):
        return f"number #{self.index} replaced by {self.token.decode()!r}"


class InsertLine:
    def __init__(self, where, line):
        self.where, self.line = where, line

    def apply(self, data: bytes) -> bytes:
        lines = data.split(b"\n")
        at = self.where % (len(lines) + 1)
        return b"\n".join(lines[:at] + [self.line] + lines[at:])

    def __str__(self):
        return f"line {self.where} inserted: {_show_bytes(self.line)}"


class HeaderEdit:
    def __init__(self, pattern, replacement):
        self.pattern, self.replacement = pattern, replacement

    def apply(self, data: bytes) -> bytes:
        return re.sub(self.pattern, lambda m: self.replacement, data, count=1)

    def __str__(self):
        return f"header {_show_bytes(self.pattern)} -> {_show_bytes(self.replacement)}"


class ByteEdit:
    def __init__(self, kind, offset, value):
        self.kind, self.offset, self.value = kind, offset, value

    def apply(self, data: bytes) -> bytes:
        at = self.offset % max(len(data), 1)
        if self.kind == "flip":
            return data[:at] + bytes([data[at] ^ (self.value or 1)]) + data[at + 1:] if data else data
        if self.kind == "cut":
            return data[:at]
        return data[:at] + bytes([self.value]) * 16 + data[at:]

    def __str__(self):
        return {"flip": f"byte {self.offset} xor {self.value or 1}", "cut": f"cut after byte {self.offset}",
                "insert": f"16 bytes {self.value} inserted at {self.offset}"}[self.kind]


def _show_bytes(data: bytes) -> str:
    text = data.decode("latin-1")
    return repr(text if len(text) <= 50 else f"{text[:30]}…({len(text)} bytes)")


def _mesh_mutation(kind: str, size: int):
    offsets = st.integers(0, max(size - 1, 0))
    header_offsets = st.integers(0, min(size, 600))
    options = [st.builds(ByteEdit, st.sampled_from(["flip", "cut", "insert"]),
                         header_offsets if kind in ("exr", "hdr", "ply") else offsets, st.integers(0, 255))]
    if kind in ("obj", "mtl", "ply"):
        options.append(st.builds(TokenEdit, st.integers(0, 400), st.sampled_from(HOSTILE_TOKENS)))
    if kind in INSERTED_LINES:
        options.append(st.builds(InsertLine, st.integers(0, 60), st.sampled_from(INSERTED_LINES[kind])))
    edits = {"ply": PLY_HEADER_EDITS, "hdr": HDR_HEADER_EDITS}.get(kind, [])
    if edits:
        options.append(st.sampled_from([HeaderEdit(p, r) for p, rs in edits for r in rs]))
    return st.one_of(options)


def _mesh_case(kind: str, base: Path, mutations) -> Case:
    data = _fresh_asset(base)
    for mutation in mutations:
        data = mutation.apply(data)
    name = f"m.{kind}"
    files = {name: data}
    scene = tiny_example("light_point.toml")
    if kind in ("hdr", "exr"):
        scene["lights"] = [{"type": "envmap", "path": name}]
        scene["render"]["integrator"] = "path"
    else:
        mesh = name
        if kind == "mtl":  # the OBJ that names it, with its mtllib line pointing at the mutated copy
            obj = base.with_suffix(".obj").read_bytes()
            files["m.obj"] = re.sub(rb"mtllib [^\n]+", b"mtllib m.mtl", obj)
            mesh = "m.obj"
        scene["objects"] = [{"mesh": mesh}]
        scene.pop("materials", None)
    files[SCENE] = to_toml(scene).encode()
    relative = base.relative_to(ASSETS)
    description = f"assets/{relative} with " + "; ".join(str(m) for m in mutations)
    case = Case("mutated meshes", description, files=files, args=render_args(), output=OUTPUT)
    if len(mutations) > 1:
        case.simpler = lambda: [_mesh_case(kind, base, [m]) for m in mutations]
    return case


@st.composite
def mutated_meshes(draw):
    """An asset file (OBJ, MTL, PLY, HDR or EXR) with one to three mutations, in a scene of its own."""
    kind = draw(st.sampled_from(sorted(MESH_BASES)))
    base = draw(st.sampled_from(MESH_BASES[kind]))
    size = base.stat().st_size
    mutations = draw(st.lists(_mesh_mutation(kind, size), min_size=1, max_size=3))
    return _mesh_case(kind, base, mutations)


# 4. Resource abuse: command-line values, output paths, special scene files, API overrides.

SMALL_SCENE = to_toml(tiny_example("light_spot.toml")).encode()
CLI_VALUES = {
    "--size": ["0x0", "8x8", "100000x100000", "1000000x1000000", "-8x8", "8x8x8", "99999999999999999999x1", "x"],
    "--spp": ["0", "-1", "1000000000", str(2**63), str(2**64), "1e3"],
    "--seed": ["-1", str(2**63), str(2**64), "x"],
    "--max-depth": ["-1", "1000000000", str(2**63), str(2**64)],
    "--time": ["nan", "inf", "-1", "0", "1e-300", "1e308"],
    "--integrator": ["whitted", "path", "ao", "bogus"],
    "--specular": ["phong", "bogus", ""],
    "--encoding": ["srgb", "bogus"],
}


@st.composite
def command_line_values(draw):
    """The small spot-light scene with one to three hostile command-line values."""
    chosen = draw(st.lists(st.sampled_from(sorted(CLI_VALUES)), min_size=1, max_size=3, unique=True))
    extra = []
    for option in chosen:
        extra += [option, draw(st.sampled_from(CLI_VALUES[option]))]
    return Case("resource abuse", "inei render scene.toml -o out.npy " + " ".join(extra),
                files={SCENE: SMALL_SCENE}, args=render_args(SCENE, OUTPUT, *extra), output=OUTPUT)


def output_path_cases() -> list[Case]:
    """Outputs that cannot be written, or that would overwrite the input."""
    files = {SCENE: SMALL_SCENE}
    long_name = "o" * 250 + ".png"
    return [
        Case("resource abuse", "-o a folder named out.png", files, render_args(SCENE, "out.png"), folders=("out.png",)),
        Case("resource abuse", "-o under a file (scene.toml/x.png)", files, render_args(SCENE, "scene.toml/x.png")),
        Case("resource abuse", "-o a dangling symlink", files, render_args(SCENE, "out.png"), output="out.png",
             links={"out.png": "missing/target.png"}),
        Case("resource abuse", "-o a symlink loop", files, render_args(SCENE, "out.png"), output="out.png",
             links={"out.png": "out.png"}),
        Case("resource abuse", "-o a 254-character name (the temporary name is longer)", files,
             render_args(SCENE, long_name), output=long_name),
        Case("resource abuse", "-o the scene file itself (a scene named x.png)", {"x.png": SMALL_SCENE},
             render_args("x.png", "x.png"), output="x.png"),
        Case("resource abuse", "--aov-dir a file", {**files, "aovs": b"a file"},
             render_args(SCENE, OUTPUT, "--aov-dir", "aovs"), output=OUTPUT),
        Case("resource abuse", "-o in a folder that does not exist", files, render_args(SCENE, "no/out.png")),
        Case("resource abuse", "-o with an unknown suffix", files, render_args(SCENE, "out.gif")),
        Case("resource abuse", "-o /proc/version (not writable)", files, render_args(SCENE, "/proc/version.png")),
    ]


def scene_file_cases() -> list[Case]:
    """Scene files that are not files, are endless, or are huge."""
    return [
        Case("resource abuse", "scene is a FIFO nobody writes to", args=render_args("fifo.toml"), fifos=("fifo.toml",)),
        Case("resource abuse", "scene is /dev/zero", args=render_args("/dev/zero")),
        Case("resource abuse", "scene is a folder", args=render_args("folder.toml"), folders=("folder.toml",)),
        Case("resource abuse", "scene does not exist", args=render_args("missing.toml")),
        Case("resource abuse", "scene is empty", files={SCENE: b""}, args=render_args(), output=OUTPUT),
        Case("resource abuse", "scene is 1 MB of one TOML string", files={SCENE: b'title = "' + b"x" * 2**20 + b'"\n'},
             args=render_args(), output=OUTPUT),
        Case("resource abuse", "scene is a 2 GB sparse file", args=render_args("sparse.toml"),
             sparse=(("sparse.toml", 2 * 2**30),)),
        Case("resource abuse", "scene is binary garbage", files={SCENE: bytes(range(256)) * 64}, args=render_args()),
    ]


API_OVERRIDES = {
    "spp": [True, "8", 2.5, -1, 0, 2**63, 2**64, 10**9, math.nan],
    "max_depth": ["8", 2.5, -1, 2**63, 10**9, None],
    "seed": ["x", -1, 2**63, 2**64, 2.5],
    "width": [10**9, 0, -8, 2.5, "8", 2**63],
    "height": [10**9, 0, True],
    "global_ambient": [math.nan, math.inf, -1.0, 1e308, "x", [1, 2]],
    "integrator": ["bogus", 3, None],
    "specular": ["bogus", ""],
    "background": [math.nan, math.inf, -1.0],
    "time_budget": [math.nan, math.inf, -1.0, 0.0],
    "bogus_setting": [1],
}


@st.composite
def api_overrides(draw):
    """``inei.render(scene, **overrides)`` with one or two hostile overrides."""
    names = draw(st.lists(st.sampled_from(sorted(API_OVERRIDES)), min_size=1, max_size=2, unique=True))
    overrides = {"width": 8, "height": 8, "spp": 1}
    overrides.update({name: draw(st.sampled_from(API_OVERRIDES[name])) for name in names})
    integrator = draw(st.sampled_from(["local", "path", "whitted"]))
    overrides.setdefault("integrator", integrator)
    shown = ", ".join(f"{k}={v!r}" for k, v in overrides.items())
    return Case("resource abuse", f"inei.render(scene, {shown})", files={SCENE: SMALL_SCENE},
                api={"scene": SCENE, "overrides": overrides})


def resource_abuse():
    return st.one_of(command_line_values(), api_overrides(),
                     st.sampled_from(output_path_cases() + scene_file_cases()))
