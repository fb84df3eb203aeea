"""The lecture's figures, regenerated: a declarative list of entries and one page that shows them.

Each :class:`Entry` is one figure of the lecture (第10回「光を当ててみる」): a title, the
formula it illustrates (in the lecture's symbols), and one or more images, each a scene
file rendered with optional overrides (:class:`SceneImage`) or a lobe figure drawn with
matplotlib (:class:`LobeImage`). :func:`build_gallery` renders them into a folder and
writes a self-contained ``index.html`` (inline CSS, no external resources, images by
relative path), with every scene file copied next to its images.

Re-running re-renders only what changed. ``OUTDIR/.gallery.json`` remembers, per entry, a
key: the SHA-256 of the scene files' text, the files they reference (meshes, their
material libraries and textures, environment maps: their bytes, or size and mtime when
large), the overrides, ``scale`` and ``spp``, the inei version and, for lobe figures, the
source of :mod:`inei.figures.lobes` and of the maths it draws, :mod:`inei.shading.lobes`.
An entry whose key matches and whose images all exist is skipped.

>>> report = build_gallery("gallery", scale=0.25, spp=1)          # doctest: +SKIP
>>> report.rendered, report.skipped, report.index                 # doctest: +SKIP
"""
from __future__ import annotations

import hashlib
import html
import json
import math
import os
import re
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional, Sequence, Union

from . import __version__
from .errors import InputError
from .io.files import atomic_write

EXAMPLES_DIR = Path(__file__).resolve().parents[1] / "examples"
MANIFEST_NAME = ".gallery.json"
INDEX_NAME = "index.html"
MANIFEST_FORMAT = 1  # bump when the manifest or the file layout changes
HASH_SIZE_LIMIT = 64 * 1024 * 1024  # bytes; larger referenced files are fingerprinted by (size, mtime)
MIN_FIGURE_DPI = 36  # lobe figures at small --scale stay legible

ProgressCallback = Callable[[int, int, str], None]  # (images done, images to render, what is being rendered)


# --- what a figure is made of --------------------------------------------------------------

@dataclass(frozen=True)
class SceneImage:
    """A scene file (relative to the examples folder) rendered with optional overrides.

    ``overrides`` are :func:`inei.api.render` keywords (``integrator="local"``,
    ``blinn_match="fit"`` ...) as sorted (name, value) pairs; build one with :func:`scene`.
    """

    scene: str
    label: str
    overrides: tuple = ()


@dataclass(frozen=True)
class LobeImage:
    """A matplotlib figure of :mod:`inei.figures.lobes`: ``figure(path, **arguments, dpi=...)``."""

    figure: str  # name of the function in inei.figures.lobes
    label: str
    arguments: tuple = ()


Image = Union[SceneImage, LobeImage]


def scene(path: str, label: str = "", **overrides) -> SceneImage:
    """A :class:`SceneImage`; the label defaults to the scene file's stem."""
    return SceneImage(path, label or Path(path).stem, tuple(sorted(overrides.items())))


def lobe_figure(figure: str, label: str, **arguments) -> LobeImage:
    return LobeImage(figure, label, tuple(sorted(arguments.items())))


@dataclass(frozen=True)
class Entry:
    """One figure of the lecture.

    Attributes
    ----------
    id : str
        Short name: the folder of its images, and what ``--only`` selects.
    title : str
        The figure's title (English).
    lecture : str
        The lecture's slide title it reproduces (Japanese, as on the slide).
    formula : str
        The formula it illustrates, plain text in the lecture's symbols.
    images : tuple of SceneImage or LobeImage
    note : str
        What to look for; scene files add their own ``description``.
    """

    id: str
    title: str
    lecture: str
    formula: str
    images: tuple
    note: str = ""


LOCAL_EQUATION = "I_tot = L_glob ⊗ K_amb + L_emi + Σ_k C_spot^k { I_amb^k + d^k (I_diff^k + I_spec^k) }"
RENDERING_EQUATION = "L_o(x, ω_o) = L_e(x, ω_o) + ∫_Ω f_r(x, ω_i, ω_o) L_i(x, ω_i) (N·ω_i) dω_i"
DIFFUSE = "I_diff = max(N·L, 0) K_diff ⊗ L_diff"
PHONG = "I_spec = max(R·V, 0)^K_shi K_spec ⊗ L_spec,  R = 2(L·N)N − L"
BLINN = "I_spec = max(N·H, 0)^K_shi K_spec ⊗ L_spec,  H = (L + V) / |L + V|"
ATTENUATION = "d = 1 / (s_c + s_l |L_pos − P| + s_q |L_pos − P|²),  I_tot = I_amb + d (I_diff + I_spec)"
SPOT = "C_spot = max(−L·L_dir, 0)^s_exp,  I_tot = C_spot { I_amb + d (I_diff + I_spec) }"

ENTRIES: tuple[Entry, ...] = (
    Entry("more_real", "Which is more real?", "どっちが「リアル」？",
          f"local model: {LOCAL_EQUATION}\npath tracer: {RENDERING_EQUATION}",
          (scene("more_real.toml", "local model", integrator="local", spp=4), scene("more_real.toml", "path tracer")),
          "The same scene, once with the classic local model and once path traced: only the second has "
          "shadows, light bounced from the coloured walls, and a ceiling lit by the room."),
    Entry("no_light", "No light, no colour", "光源が無ければ色は見えない",
          "no lights, L_emi = 0:  I_tot = 0", (scene("no_light.toml"),),
          "The colour of a thing is light it reflects; without a light source nothing is reflected."),
    Entry("light_colour", "A sphere under white, yellow and red light", "光源の光が黄色い場合 / 光源の光が赤い場合",
          "I = K ⊗ L  (⊗: per RGB channel)",
          (scene("light_white.toml", "white light"), scene("light_yellow.toml", "yellow light"),
           scene("light_red.toml", "red light")),
          "A white material reflects what the light brings: under yellow light (1, 1, 0) no blue, under red "
          "light only red. The highlight takes the light's colour too."),
    Entry("diffuse", "Diffuse shading", "拡散反射光による陰影", f"{DIFFUSE},  cos θ_i = N·L (Lambert)",
          (scene("diffuse_only.toml"),),
          "Lambert's cosine law: the incident light's density is proportional to cos θ_i; the result does not "
          "depend on where the eye is."),
    Entry("highlight_shapes", "Phong and Blinn highlight shapes", "ハイライトの形状について",
          f"Phong: {PHONG}\nBlinn: {BLINN}",
          (scene("phong_vs_blinn.toml", "same K_shi: Phong | Blinn"),
           lobe_figure("highlight_shapes", "highlight shapes (Blinn exponent 4·K_shi)", shininess=20.0)),
          "With the same K_shi Blinn's highlight is larger. With the exponent matched, on a plane seen at a "
          "grazing angle Phong's highlight stays round while Blinn's stretches toward the viewer, like the "
          "sun's reflection on water."),
    Entry("shininess", "A shininess series and its control", "輝き係数 / 輝き係数(極座標表示) / 輝き係数によるハイライトの制御",
          "cos^K_shi θ_r = max(R·V, 0)^K_shi  (Blinn: cos^K_shi θ_h = max(N·H, 0)^K_shi)",
          (scene("shininess_series.toml"),
           lobe_figure("plot_lobes", "lobes in polar coordinates", shininess=(1.0, 5.0, 20.0, 100.0),
                       incidence=(0.0, 30.0, 60.0))),
          "K_shi controls the highlight: the larger, the narrower the lobe of cos^K_shi and the smaller and "
          "sharper the highlight."),
    Entry("ambient_only", "Ambient only", "環境光成分による陰影", "I_amb = K_amb ⊗ L_amb",
          (scene("ambient_only.toml"),),
          "Indirect light taken as constant, whatever the directions: no shading at all, the sphere is a flat disc."),
    Entry("components", "Ambient, diffuse and specular, and their sum", "照明方程式",
          "I_tot = I_amb + I_diff + I_spec", (scene("components.toml"),),
          "The three components of the dichromatic reflection model and their sum, under one light."),
    Entry("light_types", "Directional, point and spot light", "光源の種類(基本的なもの): 平行光線 / 点光源 / スポットライト",
          "directional: L = −L_dir everywhere;  point: L = (L_pos − P) / |L_pos − P|;  spot: " + SPOT.split(",")[0],
          (scene("light_directional.toml", "directional"), scene("light_point.toml", "point"),
           scene("light_spot.toml", "spot")),
          "Parallel rays light the floor evenly; a point light is brightest below it; a spot light lights a cone."),
    Entry("attenuation", "The three attenuation presets", "距離に伴う減衰", ATTENUATION + "\n"
          "(s_c, s_l, s_q) = (1, 0, 0) constant, (0, 1, 0) inverse, (0, 0, 1) physical",
          (scene("attenuation_constant.toml", "constant (1, 0, 0)"),
           scene("attenuation_inverse.toml", "inverse (0, 1, 0)"),
           scene("attenuation_physical.toml", "physical (0, 0, 1)")),
          "The physical inverse-square law falls off too steeply (too dark) for a point light; the lecture's "
          "quadratic denominator lets one choose."),
    Entry("spot_exponent", "A spot exponent series", "スポットライトの場合 (広がり係数)", SPOT,
          (scene("spot_exponent_series.toml"),),
          "The spread exponent s_exp shapes the light's distribution: the larger, the tighter the pool of light."),
    Entry("several_lights", "Several lights", "最終的な陰影付け方程式 (光源の数: n)", LOCAL_EQUATION.replace("Σ_k", "Σ_{k=1}^n"),
          (scene("coloured_lights.toml"),),
          "Every light adds its own terms: coloured lights mix where they overlap and each makes a highlight."),
    Entry("constant_ambient", "A constant ambient term leaves unlit areas flat", "環境光が定数の場合",
          "I_amb = K_amb ⊗ L_amb, the same at every point and in every direction",
          (scene("ambient_vs_sky.toml", "constant ambient (local model)", integrator="local", spp=4),
           scene("ambient_vs_sky.toml", "light from the sky (path tracer)")),
          "Where no direct light arrives the constant ambient term gives no shading; light from the whole sky "
          "darkens creases and the ground under the object."),
    Entry("area_light", "An area light", "光源が面積を持っている場合", RENDERING_EQUATION,
          (scene("area_vs_point.toml"),),
          "A light with an area casts soft shadows with a penumbra; a point light's shadows are hard."),
    Entry("sky", "The sky as a light source", "天空全体が光源の場合", RENDERING_EQUATION + ",  L_i = L_sky(ω_i) when nothing is hit",
          (scene("sky_light.toml"),), "The whole sky lights the scene: soft light from every direction, dark contact shadows."),
    Entry("subsurface", "With and without subsurface scattering", "表面下散乱の有無",
          "light leaves the surface away from where it entered (random walk: σ_s, σ_a, mean free path 1/σ_t)",
          (scene("subsurface.toml"),),
          "Without subsurface scattering the surface is opaque; with it light enters, scatters and leaves "
          "elsewhere, softening the shading and glowing through thin parts."),
    Entry("blinn_match", "Blinn's exponent matched to Phong's", "中間ベクトルを用いる方法 (Blinn-Phong)",
          "n_Blinn ≈ 4·n_Phong (rule), or the n_Blinn minimising ‖cos^n_Phong θ_r − cos^n_Blinn θ_h‖₂ over V (fit)",
          (scene("phong_vs_blinn.toml", "same K_shi: Phong | Blinn"),
           scene("blinn_matched.toml", "blinn_match = rule: Phong | Blinn 4·K_shi"),
           scene("blinn_matched.toml", "blinn_match = fit: Phong | Blinn fitted", blinn_match="fit"),
           lobe_figure("plot_exponent_match", "exponent matching")),
          "H moves half as fast as V, so with the same K_shi Blinn's lobe is about twice as wide in angle; "
          "[render] blinn_match = \"rule\" or \"fit\" (or --blinn-match) renders Blinn-Phong materials with the "
          "matched exponent."),
)


# --- keys: what an entry's images depend on --------------------------------------------------

def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def file_fingerprint(path: Path) -> str:
    """SHA-256 of a file's bytes; (size, mtime) for files over ``HASH_SIZE_LIMIT``; "missing"."""
    try:
        stat = path.stat()
    except OSError:
        return "missing"
    if stat.st_size > HASH_SIZE_LIMIT:
        return f"size={stat.st_size} mtime_ns={stat.st_mtime_ns}"
    return _sha256(path.read_bytes())


_LIBRARY_LINE = re.compile(r"^\s*mtllib\s+(.+?)\s*$", re.MULTILINE)
_TEXTURE_LINE = re.compile(r"^\s*(?:map_\w+|bump|disp|decal|refl)\s+(.+?)\s*$", re.MULTILINE | re.IGNORECASE)


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _texture_names(arguments: str) -> list[str]:
    """The file names of an MTL texture statement: its tokens that are not options or their values."""
    return [token for token in arguments.split()
            if not token.startswith("-") and not _is_number(token) and token.lower() not in ("on", "off")]


def _mesh_references(mesh: Path) -> list[Path]:
    """An OBJ's material libraries and their textures (other formats carry their own data)."""
    if mesh.suffix.lower() != ".obj" or not mesh.is_file() or mesh.stat().st_size > HASH_SIZE_LIMIT:
        return []
    references = []
    text = mesh.read_text(encoding="utf-8", errors="replace")
    for line in _LIBRARY_LINE.findall(text):
        for name in line.split():
            library = mesh.parent / name
            references.append(library)
            if library.is_file():
                for arguments in _TEXTURE_LINE.findall(library.read_text(encoding="utf-8", errors="replace")):
                    references += [library.parent / name for name in _texture_names(arguments)]
    return references


def referenced_files(scene_path: Path, text: str) -> list[Path]:
    """Files a scene file names (meshes, environment maps) and the files those name."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return []  # rendering will report the syntax error
    base = scene_path.parent
    files = []
    for item in data.get("objects", []) if isinstance(data.get("objects"), list) else []:
        if isinstance(item, dict) and isinstance(item.get("mesh"), str):
            mesh = base / item["mesh"]
            files += [mesh] + _mesh_references(mesh)
    for light in data.get("lights", []) if isinstance(data.get("lights"), list) else []:
        if isinstance(light, dict) and isinstance(light.get("path"), str):
            files.append(base / light["path"])
    return files


def _lobes_source() -> str:
    """Fingerprints of the lobe figures' code: the drawing and the maths it draws."""
    from .figures import lobes as lobe_figures
    from .shading import lobes as lobe_maths

    return " ".join(file_fingerprint(Path(module.__file__)) for module in (lobe_figures, lobe_maths))


def image_key(image: Image, examples_dir: Path) -> dict:
    """What one image depends on, as JSON-able data."""
    if isinstance(image, LobeImage):
        return {"figure": image.figure, "arguments": repr(image.arguments), "source": _lobes_source()}
    path = examples_dir / image.scene
    try:
        text = path.read_text(encoding="utf-8")
    except OSError:
        return {"scene": image.scene, "text": "missing", "overrides": repr(image.overrides)}
    references = {os.path.relpath(f, path.parent): file_fingerprint(f) for f in referenced_files(path, text)}
    return {"scene": image.scene, "text": _sha256(text.encode("utf-8")), "references": references,
            "overrides": repr(image.overrides)}


def entry_dependencies(entry: Entry, examples_dir: Path, scale: float, spp: Optional[int]) -> dict:
    """Everything an entry's images depend on: each image's files and overrides, the run's scale and spp, inei's version."""
    return {"format": MANIFEST_FORMAT, "version": __version__, "scale": scale, "spp": spp,
            "images": [[image.label, image_key(image, examples_dir)] for image in entry.images]}


def entry_key(entry: Entry, examples_dir: Path, scale: float, spp: Optional[int]) -> str:
    """SHA-256 over :func:`entry_dependencies`."""
    return dependencies_key(entry_dependencies(entry, examples_dir, scale, spp))


def dependencies_key(dependencies: dict) -> str:
    return _sha256(json.dumps(dependencies, sort_keys=True, ensure_ascii=True).encode("ascii"))


def _run_value(name: str, value) -> str:
    if value is None:
        return "each scene's own" if name == "spp" else "none"
    return str(value)


def _image_changes(label: str, old: dict, new: dict) -> list[str]:
    """Why one image's dependencies differ, in words."""
    if "figure" in new:
        if old.get("source") != new.get("source"):
            return ["the lobe figures' code changed"]
        return [f"the arguments of {label!r} changed"] if old != new else []
    changes = []
    scene = new.get("scene")
    if old.get("scene") != scene:
        return [f"{label!r} now renders {scene}"]
    if old.get("text") != new.get("text"):
        changes.append(f"{scene} changed" if new.get("text") != "missing" else f"{scene} is missing")
    old_references, new_references = old.get("references", {}), new.get("references", {})
    for name in sorted(set(old_references) | set(new_references)):
        if old_references.get(name) != new_references.get(name):
            changes.append(f"{name} (used by {scene}) changed")
    if old.get("overrides") != new.get("overrides"):
        changes.append(f"the overrides of {label!r} changed")
    return changes


def stale_reason(record: Optional[dict], dependencies: dict) -> Optional[str]:
    """Why a rendered entry is out of date (``--spp changed (4 → 16)``, ``cornell_box.toml changed``), or None."""
    if record is None:
        return None
    if record.get("key") is None:
        return "its render was interrupted"
    if record.get("key") == dependencies_key(dependencies):
        return None
    old = record.get("dependencies")
    if not isinstance(old, dict):
        return "it was rendered by an older gallery"
    reasons = []
    if old.get("version") != dependencies["version"]:
        reasons.append(f"inei changed ({old.get('version')} → {dependencies['version']})")
    for name in ("scale", "spp"):
        if old.get(name) != dependencies[name]:
            reasons.append(f"--{name} changed ({_run_value(name, old.get(name))} → "
                           f"{_run_value(name, dependencies[name])})")
    old_images = {label: key for label, key in old.get("images", [])}
    for label, key in dependencies["images"]:
        if label not in old_images:
            reasons.append(f"{label!r} is new")
        else:
            reasons.extend(_image_changes(label, old_images[label], key))
    return "; ".join(dict.fromkeys(reasons)) or "its settings changed"


# --- rendering -------------------------------------------------------------------------------

@dataclass
class ImageRecord:
    """One image written: its file (relative to OUTDIR), size, cost, and the scene copy it came from."""

    file: str
    label: str
    width: int
    height: int
    seconds: float
    spp: Optional[int] = None
    interrupted: bool = False
    scene_file: Optional[str] = None  # the copied .toml, relative to OUTDIR


@dataclass
class GalleryReport:
    """What :func:`build_gallery` did.

    Attributes
    ----------
    outdir, index : Path
        The folder and its ``index.html``.
    rendered, skipped : list of str
        Entry ids rendered in this run, and those whose images were up to date.
    failed : dict of str to str
        Entry id -> the one-line error that stopped it (bad or missing scene files).
    seconds : float
        Wall time of the whole run.
    interrupted : bool
        Ctrl-C stopped a progressive render: the run stopped there, and that entry will be
        rendered again next time (its partial images are shown meanwhile).
    """

    outdir: Path
    index: Path
    rendered: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    failed: dict = field(default_factory=dict)
    seconds: float = 0.0
    interrupted: bool = False


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_") or "image"


def image_files(entry: Entry) -> list[str]:
    """Each image's PNG, relative to OUTDIR: ``ID/NN_LABEL.png``."""
    return [f"{entry.id}/{k:02d}_{_slug(image.label)}.png" for k, image in enumerate(entry.images)]


def _scaled(size: int, scale: float) -> int:
    return max(1, int(round(size * scale)))


def _png_size(path: Path) -> tuple[int, int]:
    from PIL import Image as PILImage

    with PILImage.open(path) as png:
        return png.size


def _copy_text(source: Path, destination: Path) -> None:
    text = source.read_text(encoding="utf-8")
    if destination.exists() and destination.read_text(encoding="utf-8") == text:
        return
    with atomic_write(destination) as temp:
        temp.write_text(text, encoding="utf-8")


def render_scene_image(image: SceneImage, examples_dir: Path, outdir: Path, file: str,
                       scale: float, spp: Optional[int]) -> ImageRecord:
    """Render one scene file (scaled, with overrides) to ``outdir/file`` and copy the scene beside it."""
    from . import api

    source = examples_dir / image.scene
    loaded = api.load_scene(source)
    overrides = dict(image.overrides)
    width, height = _scaled(loaded.camera.width, scale), _scaled(loaded.camera.height, scale)
    if spp is not None:
        overrides["spp"] = spp
    result = api.render(loaded, width=width, height=height, **overrides)
    path = outdir / file
    result.save(path)
    copy = f"{Path(file).parent.as_posix()}/{Path(image.scene).name}"
    _copy_text(source, outdir / copy)
    return ImageRecord(file=file, label=image.label, width=result.image.shape[1], height=result.image.shape[0],
                       seconds=result.seconds, spp=result.spp, interrupted=bool(result.interrupted), scene_file=copy)


def render_lobe_image(image: LobeImage, outdir: Path, file: str, scale: float) -> ImageRecord:
    """Draw one lobe figure to ``outdir/file``."""
    from .figures import lobes
    from .figures.output import FIGURE_DPI

    started = time.perf_counter()
    dpi = max(MIN_FIGURE_DPI, int(round(FIGURE_DPI * scale)))
    path = getattr(lobes, image.figure)(outdir / file, **dict(image.arguments), dpi=dpi)
    width, height = _png_size(path)
    return ImageRecord(file=file, label=image.label, width=width, height=height,
                       seconds=time.perf_counter() - started)


def _read_manifest(path: Path) -> dict:
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
        return {}
    entries = manifest.get("entries")
    return entries if isinstance(entries, dict) else {}


def _write_json(path: Path, data) -> None:
    with atomic_write(path) as temp:
        temp.write_text(json.dumps(data, indent=1, ensure_ascii=False, sort_keys=True) + "\n", encoding="utf-8")


def _is_current(record: Optional[dict], key: str, outdir: Path) -> bool:
    return (record is not None and record.get("key") == key
            and all((outdir / image["file"]).is_file() for image in record.get("images", [])))


def select_entries(only: Optional[Sequence[str]], entries: Sequence[Entry] = ENTRIES) -> list[Entry]:
    """The entries named by ``only`` (all when None); :class:`InputError` for an unknown id."""
    if only is None:
        return list(entries)
    known = {entry.id: entry for entry in entries}
    unknown = [name for name in only if name not in known]
    if unknown:
        raise InputError(None, "--only", f"unknown entry {unknown[0]!r}; the entries are {', '.join(known)}")
    return [known[name] for name in dict.fromkeys(only)]


def build_gallery(
    outdir: Union[str, os.PathLike],
    *,
    scale: float = 1.0,
    spp: Optional[int] = None,
    progress: Optional[ProgressCallback] = None,
    only: Optional[Sequence[str]] = None,
    force: bool = False,
    entries: Sequence[Entry] = ENTRIES,
    examples_dir: Union[str, os.PathLike, None] = None,
) -> GalleryReport:
    """Render the gallery's entries into ``outdir`` and write its ``index.html``.

    Parameters
    ----------
    outdir : path
        Created if missing; holds ``index.html``, ``.gallery.json`` and one folder per entry.
    scale : float
        Multiplies every scene's resolution (and the lobe figures' dpi); e.g. 0.25 for a quick run.
    spp : int, optional
        Samples per pixel for every scene (default: each scene's own).
    progress : callable, optional
        ``progress(done, total, label)`` over the images to render in this run.
    only : sequence of str, optional
        Entry ids to render; the page still lists every entry (those not rendered yet say so).
    force : bool
        Re-render even entries whose key matches.
    entries : sequence of Entry
        The figures (default: the lecture's, :data:`ENTRIES`).
    examples_dir : path, optional
        Where the scene files are (default: the repository's ``examples/``).

    Returns
    -------
    GalleryReport
    """
    started = time.perf_counter()
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
        raise InputError(None, "--scale", f"must be a number > 0, got {scale!r}")
    if spp is not None and (not isinstance(spp, int) or spp < 1):
        raise InputError(None, "--spp", f"must be a positive integer, got {spp!r}")
    ids = [entry.id for entry in entries]
    if len(set(ids)) != len(ids):
        raise ValueError("gallery entry ids must be unique")
    selected = select_entries(only, entries)
    outdir = Path(outdir)
    if outdir.exists() and not outdir.is_dir():
        raise InputError(outdir, "OUTDIR", "is not a folder")
    outdir.mkdir(parents=True, exist_ok=True)
    examples_dir = Path(examples_dir) if examples_dir is not None else EXAMPLES_DIR
    manifest_path = outdir / MANIFEST_NAME
    manifest = _read_manifest(manifest_path)
    report = GalleryReport(outdir=outdir, index=outdir / INDEX_NAME)

    # Plan: which entries are out of date
    dependencies = {entry.id: entry_dependencies(entry, examples_dir, scale, spp) for entry in entries}
    keys = {entry_id: dependencies_key(data) for entry_id, data in dependencies.items()}
    to_render = [e for e in selected if force or not _is_current(manifest.get(e.id), keys[e.id], outdir)]
    report.skipped = [e.id for e in selected if e not in to_render]
    total = sum(len(entry.images) for entry in to_render)
    done = 0

    # Render, saving the manifest after each entry so an interrupted run keeps what it finished
    for entry in to_render:
        (outdir / entry.id).mkdir(exist_ok=True)
        records = []
        try:
            for image, file in zip(entry.images, image_files(entry)):
                if progress is not None:
                    progress(done, total, f"{entry.id}: {image.label}")
                if isinstance(image, LobeImage):
                    records.append(render_lobe_image(image, outdir, file, scale))
                else:
                    records.append(render_scene_image(image, examples_dir, outdir, file, scale, spp))
                    report.interrupted = records[-1].interrupted
                done += 1
                if report.interrupted:
                    break
        except InputError as error:
            report.failed[entry.id] = error.line()
            done += len(entry.images) - len(records)
            manifest.pop(entry.id, None)
        else:
            complete = not report.interrupted
            if complete:
                report.rendered.append(entry.id)
            manifest[entry.id] = {"key": keys[entry.id] if complete else None, "scale": scale, "spp": spp,
                                  "dependencies": dependencies[entry.id],
                                  "images": [record.__dict__ for record in records]}
        _write_json(manifest_path, {"format": MANIFEST_FORMAT, "entries": manifest})
        if report.interrupted:
            break
    if progress is not None:
        progress(done, total, "index.html")

    page = gallery_page(entries, manifest, examples_dir, outdir, report.failed, dependencies)
    with atomic_write(report.index) as temp:
        temp.write_text(page, encoding="utf-8")
    report.seconds = time.perf_counter() - started
    return report


# --- the page --------------------------------------------------------------------------------

PAGE_STYLE = """
:root { --ink: #1d1d1f; --muted: #5f6368; --rule: #d9d9de; --paper: #fbfbfd; --accent: #b3261e; }
* { box-sizing: border-box; }
body { margin: 0; font: 16px/1.5 system-ui, -apple-system, "Segoe UI", "Noto Sans", "Noto Sans CJK JP", sans-serif;
       color: var(--ink); background: var(--paper); }
header, main, footer { max-width: 72rem; margin: 0 auto; padding: 0 1.25rem; }
header { padding-top: 2rem; }
h1 { margin: 0 0 .25rem; font-size: 1.8rem; }
header p { margin: .25rem 0; color: var(--muted); }
nav ol { columns: 2 18rem; padding-left: 1.5rem; }
section.entry { border-top: 1px solid var(--rule); padding: 1.5rem 0; }
h2 { margin: 0; font-size: 1.3rem; }
.lecture { margin: .1rem 0 .6rem; color: var(--muted); }
.formula { font-family: "STIX Two Math", "Cambria Math", "DejaVu Serif", Georgia, serif; font-size: 1.05rem;
           white-space: pre-wrap; background: #fff; border-left: 3px solid var(--accent); padding: .5rem .8rem;
           margin: .5rem 0; overflow-x: auto; }
.note { margin: .5rem 0; }
.images { display: flex; flex-wrap: wrap; gap: 1rem; align-items: flex-start; margin: .75rem 0; }
figure { margin: 0; max-width: 100%; }
figure img { display: block; max-width: 100%; height: auto; background: #000; image-rendering: auto; }
figure.plot img { background: #fff; }
figcaption { font-size: .85rem; color: var(--muted); margin-top: .3rem; }
details { margin: .5rem 0; }
summary { cursor: pointer; color: var(--muted); }
pre.scene { background: #f1f1f4; padding: .75rem; overflow-x: auto; font-size: .8rem; line-height: 1.35; }
.missing, .failed { color: var(--accent); }
footer { color: var(--muted); font-size: .85rem; padding-bottom: 2rem; }
"""


def _e(text) -> str:
    return html.escape(str(text), quote=True)


def _image_caption(image: dict) -> str:
    parts = [image.get("label", ""), f"{image['width']}×{image['height']}"]
    if image.get("spp") is not None:
        parts.append(f"{image['spp']} spp" + (" (interrupted)" if image.get("interrupted") else ""))
    parts.append(f"{image.get('seconds', 0.0):.2f} s")
    return " · ".join(p for p in parts if p)


def _scene_description(path: Path) -> str:
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return ""
    description = data.get("description")
    return description if isinstance(description, str) else ""


def _entry_html(entry: Entry, record: Optional[dict], examples_dir: Path, failure: Optional[str],
                stale: Optional[str]) -> str:
    out = [f'<section class="entry" id="{_e(entry.id)}">',
           f'<h2><a href="#{_e(entry.id)}">{_e(entry.title)}</a></h2>',
           f'<p class="lecture" lang="ja">{_e(entry.lecture)}</p>',
           f'<p class="formula">{_e(entry.formula)}</p>']
    if entry.note:
        out.append(f'<p class="note">{_e(entry.note)}</p>')
    if failure is not None:
        out.append(f'<p class="failed">Not rendered: {_e(failure)}</p>')
    elif record is None:
        out.append('<p class="missing">Not rendered yet: run <code>inei gallery</code> for this entry.</p>')
    elif stale:
        out.append(f'<p class="missing">Out of date ({_e(stale)}): run <code>inei gallery</code> again.</p>')
    if record is not None:
        out.append('<div class="images">')
        for image, spec in zip(record["images"], entry.images):
            kind = "plot" if isinstance(spec, LobeImage) else "render"
            out.append(f'<figure class="{kind}"><img src="{_e(image["file"])}" width="{image["width"]}" '
                       f'height="{image["height"]}" alt="{_e(entry.title + ": " + image.get("label", ""))}" '
                       f'loading="eager"><figcaption>{_e(_image_caption(image))}</figcaption></figure>')
        out.append("</div>")
    seen = set()
    for spec in entry.images:
        if isinstance(spec, LobeImage):
            if spec.figure not in seen:
                seen.add(spec.figure)
                arguments = ", ".join(f"{k}={v!r}" for k, v in spec.arguments)
                out.append(f'<p class="source">Figure: <code>inei.figures.lobes.{_e(spec.figure)}'
                           f'({_e(arguments)})</code></p>')
            continue
        if spec.scene in seen:
            continue
        seen.add(spec.scene)
        source = examples_dir / spec.scene
        description = _scene_description(source)
        if description:
            out.append(f'<p class="note">{_e(Path(spec.scene).name)}: {_e(description)}</p>')
        copy = f"{entry.id}/{Path(spec.scene).name}"
        overrides = [", ".join(f"{k} = {v!r}" for k, v in s.overrides) for s in entry.images
                     if isinstance(s, SceneImage) and s.scene == spec.scene and s.overrides]
        try:
            text = source.read_text(encoding="utf-8")
        except OSError:
            text = None
        out.append('<details class="scene">')
        out.append(f'<summary>Scene file: {_e(Path(spec.scene).name)}'
                   + (f" (rendered also with {_e('; '.join(overrides))})" if overrides else "") + "</summary>")
        if text is None:
            out.append(f'<p class="missing">{_e(spec.scene)} does not exist yet.</p>')
        else:
            if record is not None:
                out.append(f'<p><a href="{_e(copy)}" download>{_e(Path(spec.scene).name)}</a></p>')
            out.append(f'<pre class="scene">{_e(text)}</pre>')
        out.append("</details>")
    out.append("</section>")
    return "\n".join(out)


def gallery_page(entries: Sequence[Entry], manifest: dict, examples_dir: Path, outdir: Path,
                 failed: Optional[dict] = None, dependencies: Optional[dict] = None) -> str:
    """The self-contained ``index.html`` for ``entries`` and what the manifest says was rendered.

    ``dependencies`` (entry id → :func:`entry_dependencies` of this run) marks the entries
    whose images are out of date, with the reason (:func:`stale_reason`).
    """
    failed, dependencies = failed or {}, dependencies or {}
    sections, links = [], []
    total_seconds = 0.0
    for entry in entries:
        record = manifest.get(entry.id)
        if record is not None and not all((outdir / image["file"]).is_file() for image in record.get("images", [])):
            record = None
        current = dependencies.get(entry.id)
        stale = stale_reason(record, current) if current is not None else None
        if record is not None:
            total_seconds += sum(image.get("seconds", 0.0) for image in record["images"])
        sections.append(_entry_html(entry, record, examples_dir, failed.get(entry.id), stale))
        links.append(f'<li><a href="#{_e(entry.id)}">{_e(entry.title)}</a> <span lang="ja">{_e(entry.lecture)}</span></li>')
    return "\n".join([
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>inei: the lecture's figures</title>",
        f"<style>{PAGE_STYLE}</style>",
        "</head>",
        "<body>",
        "<header>",
        "<h1>Light and shading: the lecture's figures</h1>",
        '<p lang="ja">コンピュータグラフィックス 第10回：光を当ててみる (リアリティの基本は陰影)</p>',
        "<p>Every image was rendered by inei from the scene file shown with it; "
        "regenerate them with <code>inei gallery OUTDIR</code>.</p>",
        f'<nav><ol>{"".join(links)}</ol></nav>',
        "</header>",
        "<main>",
        *sections,
        "</main>",
        f"<footer>inei {_e(__version__)} · total render time {total_seconds:.1f} s</footer>",
        "</body>",
        "</html>",
        "",
    ])
