"""The gallery: its entries cover the lecture, it re-renders only what changed, and its page opens in a browser.

Most tests replace the renderer with a fake that returns a small gradient (they test the
gallery, not the renderer). The browser test renders the real gallery at a small scale
and opens it in Debian's chromium through Playwright; it fails, not skips, when either
is missing.
"""
from __future__ import annotations

import json
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from inei import api, gallery
from inei.errors import InputError
from inei.result import RenderResult

from tests.paths import EXAMPLES

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
BROWSER_SCALE = 0.2
BROWSER_SPP = 1
PAGE_TIMEOUT_MS = 30_000

# The lecture's figures the issue lists, each by the entry that reproduces it.
LECTURE_FIGURES = ("more_real", "no_light", "light_colour", "diffuse", "highlight_shapes", "shininess",
                   "ambient_only", "components", "light_types", "attenuation", "spot_exponent",
                   "several_lights", "constant_ambient", "area_light", "sky", "subsurface", "blinn_match")


# --- a fake renderer and a small set of entries ---------------------------------------------

class FakeRenderer:
    """Stands in for :func:`inei.api.render`: a gradient the scene's (overridden) size, and a call log."""

    def __init__(self):
        self.calls = []

    def __call__(self, scene, *, aovs=False, time_budget=None, progress=None, **overrides):
        scene = api.apply_overrides(scene, **overrides)
        width, height = scene.camera.width, scene.camera.height
        self.calls.append((Path(scene.path).name, width, height, scene.settings.spp, dict(overrides)))
        ramp = np.linspace(0.0, 1.0, width, dtype=np.float32)
        image = np.broadcast_to(ramp[None, :, None], (height, width, 3)).copy()
        return RenderResult(image=image, encoding="clamp", spp=scene.settings.spp, seconds=0.01)

    def scenes(self):
        return [call[0] for call in self.calls]


@pytest.fixture
def fake_render(monkeypatch):
    renderer = FakeRenderer()
    monkeypatch.setattr(api, "render", renderer)
    return renderer


@pytest.fixture
def examples(tmp_path):
    """A copy of the examples folder, free to edit."""
    copy = tmp_path / "examples"
    shutil.copytree(EXAMPLES, copy)
    return copy


SMALL_ENTRIES = (
    gallery.Entry("diffuse", "Diffuse shading", "拡散反射光による陰影", gallery.DIFFUSE,
                  (gallery.scene("diffuse_only.toml"),)),
    gallery.Entry("colours", "Coloured light", "光源の光が赤い場合", "I = K ⊗ L",
                  (gallery.scene("light_white.toml", "white"), gallery.scene("light_red.toml", "red"))),
    gallery.Entry("matched", "Matched", "Blinn-Phong", "n_Blinn ≈ 4·n_Phong",
                  (gallery.scene("blinn_matched.toml", "fit", blinn_match="fit"),)),
)


def build(outdir, examples, **options):
    return gallery.build_gallery(outdir, entries=SMALL_ENTRIES, examples_dir=examples, **options)


class PageParser(HTMLParser):
    """Collects the page's sections, images, links and text per entry."""

    def __init__(self):
        super().__init__()
        self.sections: dict[str, dict] = {}
        self.resources: list[str] = []
        self._current = None
        self._capture = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "section" and "entry" in attrs.get("class", ""):
            self._current = self.sections.setdefault(attrs["id"], {"images": [], "title": "", "formula": "",
                                                                   "scene": ""})
        for name in ("src", "href"):
            if name in attrs and not attrs[name].startswith("#"):
                self.resources.append(attrs[name])
        if self._current is None:
            return
        if tag == "img":
            self._current["images"].append(attrs["src"])
        elif tag == "h2":
            self._capture = "title"
        elif tag == "p" and attrs.get("class") == "formula":
            self._capture = "formula"
        elif tag == "pre" and attrs.get("class") == "scene":
            self._capture = "scene"

    def handle_endtag(self, tag):
        if tag in ("h2", "p", "pre"):
            self._capture = None
        if tag == "section":
            self._current = None

    def handle_data(self, data):
        if self._current is not None and self._capture:
            self._current[self._capture] += data


def parse_page(path: Path) -> PageParser:
    parser = PageParser()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


# --- the entries ----------------------------------------------------------------------------

def test_every_figure_of_the_issue_has_an_entry():
    ids = [entry.id for entry in gallery.ENTRIES]
    assert len(ids) == len(set(ids))
    assert set(LECTURE_FIGURES) <= set(ids)


@pytest.mark.parametrize("entry", gallery.ENTRIES, ids=lambda e: e.id)
def test_every_entry_has_a_title_formula_and_images(entry):
    assert entry.title and entry.lecture and entry.formula and entry.images
    labels = [image.label for image in entry.images]
    assert all(labels) and len(set(gallery.image_files(entry))) == len(labels)
    from inei.figures import lobes

    for image in entry.images:
        if isinstance(image, gallery.LobeImage):
            assert callable(getattr(lobes, image.figure))


def test_local_model_scenes_of_the_gallery_exist_and_load():
    """The local-model examples exist now; the path tracer's are checked by the browser test."""
    for entry in gallery.ENTRIES:
        for image in entry.images:
            path = gallery.EXAMPLES_DIR / image.scene if isinstance(image, gallery.SceneImage) else None
            if path is not None and path.exists():
                api.apply_overrides(api.load_scene(path), **dict(image.overrides))


def test_which_is_more_real_renders_one_scene_both_ways():
    entry = next(e for e in gallery.ENTRIES if e.id == "more_real")
    scenes = {image.scene for image in entry.images}
    integrators = {dict(image.overrides).get("integrator") for image in entry.images}
    assert len(scenes) == 1 and integrators == {"local", None}


# --- building, with the fake renderer -------------------------------------------------------

def test_build_writes_images_scene_copies_manifest_and_page(tmp_path, examples, fake_render):
    outdir = tmp_path / "out"
    report = build(outdir, examples, scale=0.1, spp=2)
    assert report.rendered == ["diffuse", "colours", "matched"] and not report.skipped and not report.failed
    assert fake_render.scenes() == ["diffuse_only.toml", "light_white.toml", "light_red.toml", "blinn_matched.toml"]
    assert {call[1:4] for call in fake_render.calls[:1]} == {(40, 40, 2)}  # 400×400 at scale 0.1, spp 2
    assert fake_render.calls[-1][4]["blinn_match"] == "fit"
    for entry in SMALL_ENTRIES:
        for file in gallery.image_files(entry):
            assert (outdir / file).is_file()
    assert (outdir / "colours" / "light_red.toml").read_text() == (examples / "light_red.toml").read_text()
    manifest = json.loads((outdir / gallery.MANIFEST_NAME).read_text())
    assert set(manifest["entries"]) == {"diffuse", "colours", "matched"}
    assert not list(outdir.rglob("*.tmp*"))  # atomic writes leave nothing behind

    page = parse_page(report.index)
    assert set(page.sections) == {"diffuse", "colours", "matched"}
    for entry in SMALL_ENTRIES:
        section = page.sections[entry.id]
        assert entry.title in section["title"] and section["formula"] == entry.formula
        assert section["images"] == gallery.image_files(entry)
        assert "[camera]" in section["scene"]
    assert all(not re.match(r"^[a-z]+:", resource) and not resource.startswith("/") for resource in page.resources)
    assert all((outdir / resource).is_file() for resource in page.resources)


def test_a_second_run_renders_nothing(tmp_path, examples, fake_render):
    outdir = tmp_path / "out"
    build(outdir, examples, scale=0.1)
    first_page = (outdir / gallery.INDEX_NAME).read_text()
    fake_render.calls.clear()
    report = build(outdir, examples, scale=0.1)
    assert fake_render.calls == [] and report.rendered == []
    assert report.skipped == ["diffuse", "colours", "matched"]
    assert (outdir / gallery.INDEX_NAME).read_text() == first_page


def test_editing_one_scene_renders_only_its_entry(tmp_path, examples, fake_render):
    outdir = tmp_path / "out"
    build(outdir, examples, scale=0.1)
    path = examples / "light_red.toml"
    path.write_text(path.read_text().replace("shininess = 40", "shininess = 41"))
    fake_render.calls.clear()
    report = build(outdir, examples, scale=0.1)
    assert report.rendered == ["colours"] and report.skipped == ["diffuse", "matched"]
    assert fake_render.scenes() == ["light_white.toml", "light_red.toml"]
    assert "shininess = 41" in (outdir / "colours" / "light_red.toml").read_text()


@pytest.mark.parametrize("change", [{"scale": 0.2}, {"spp": 3}])
def test_scale_and_spp_are_part_of_the_key(tmp_path, examples, fake_render, change):
    outdir = tmp_path / "out"
    build(outdir, examples, scale=0.1)
    fake_render.calls.clear()
    report = build(outdir, examples, **{"scale": 0.1, **change})
    assert report.rendered == ["diffuse", "colours", "matched"]


def test_a_deleted_image_is_rendered_again_and_force_renders_all(tmp_path, examples, fake_render):
    outdir = tmp_path / "out"
    build(outdir, examples, scale=0.1)
    (outdir / gallery.image_files(SMALL_ENTRIES[0])[0]).unlink()
    assert build(outdir, examples, scale=0.1).rendered == ["diffuse"]
    assert build(outdir, examples, scale=0.1, force=True).rendered == ["diffuse", "colours", "matched"]


def test_the_inei_version_is_part_of_the_key(tmp_path, examples, fake_render, monkeypatch):
    outdir = tmp_path / "out"
    build(outdir, examples, scale=0.1)
    monkeypatch.setattr(gallery, "__version__", "99.0")
    assert build(outdir, examples, scale=0.1).rendered == ["diffuse", "colours", "matched"]


def test_a_changed_mesh_invalidates_the_scene_that_uses_it(tmp_path, fake_render):
    mesh = tmp_path / "tri.obj"
    mesh.write_text("mtllib tri.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n")
    (tmp_path / "tri.mtl").write_text("newmtl a\nKd 0.5 0.5 0.5\nmap_Kd tex.png\n")
    (tmp_path / "tex.png").write_bytes(b"one")
    (tmp_path / "tri.toml").write_text('[[objects]]\nmesh = "tri.obj"\n')
    image = gallery.scene("tri.toml")
    entry = gallery.Entry("tri", "t", "t", "f", (image,))
    key = gallery.entry_key(entry, tmp_path, 1.0, None)
    assert gallery.entry_key(entry, tmp_path, 1.0, None) == key
    for path, content in (("tri.obj", mesh.read_text() + "\n"), ("tri.mtl", "newmtl a\nKd 1 1 1\nmap_Kd tex.png\n"),
                          ("tex.png", b"two")):
        target = tmp_path / path
        target.write_bytes(content) if isinstance(content, bytes) else target.write_text(content)
        new_key = gallery.entry_key(entry, tmp_path, 1.0, None)
        assert new_key != key, path
        key = new_key


def test_only_renders_the_named_entries_and_the_page_lists_all(tmp_path, examples, fake_render):
    outdir = tmp_path / "out"
    report = build(outdir, examples, scale=0.1, only=["colours"])
    assert report.rendered == ["colours"] and fake_render.scenes() == ["light_white.toml", "light_red.toml"]
    page = parse_page(report.index)
    assert set(page.sections) == {"diffuse", "colours", "matched"}
    assert page.sections["diffuse"]["images"] == [] and "[camera]" in page.sections["diffuse"]["scene"]
    with pytest.raises(InputError, match="--only: unknown entry 'nope'"):
        build(outdir, examples, only=["nope"])


@pytest.mark.parametrize("options, field", [({"scale": 0}, "--scale"), ({"scale": float("nan")}, "--scale"),
                                            ({"spp": 0}, "--spp")])
def test_bad_options_are_input_errors(tmp_path, examples, options, field):
    with pytest.raises(InputError, match=field):
        build(tmp_path / "out", examples, **options)


def test_a_bad_scene_fails_its_entry_only(tmp_path, examples, fake_render):
    (examples / "light_red.toml").write_text("[camera]\nfov = 500\n")
    outdir = tmp_path / "out"
    report = build(outdir, examples, scale=0.1)
    assert report.rendered == ["diffuse", "matched"]
    assert list(report.failed) == ["colours"] and "camera.fov" in report.failed["colours"]
    assert "Not rendered" in (outdir / gallery.INDEX_NAME).read_text()
    fake_render.calls.clear()
    (examples / "light_red.toml").write_text((EXAMPLES / "light_red.toml").read_text())
    assert build(outdir, examples, scale=0.1).rendered == ["colours"]


def test_an_interrupted_render_stops_the_run_and_is_rendered_again(tmp_path, examples, fake_render, monkeypatch):
    outdir = tmp_path / "out"
    honest = FakeRenderer.__call__

    def interrupted_on_red(self, scene, **options):
        result = honest(self, scene, **options)
        result.interrupted = Path(scene.path).name == "light_red.toml"
        return result

    monkeypatch.setattr(FakeRenderer, "__call__", interrupted_on_red)
    report = build(outdir, examples, scale=0.1)
    assert report.interrupted and report.rendered == ["diffuse"]
    assert fake_render.scenes() == ["diffuse_only.toml", "light_white.toml", "light_red.toml"]
    assert "interrupted" in (outdir / gallery.INDEX_NAME).read_text()
    monkeypatch.setattr(FakeRenderer, "__call__", honest)
    report = build(outdir, examples, scale=0.1)
    assert not report.interrupted and report.rendered == ["colours", "matched"] and report.skipped == ["diffuse"]


def test_progress_counts_the_images_to_render(tmp_path, examples, fake_render):
    calls = []
    build(tmp_path / "out", examples, scale=0.1, progress=lambda done, total, label: calls.append((done, total)))
    assert calls[0] == (0, 4) and calls[-1] == (4, 4)


@pytest.mark.slow
def test_lobe_figures_are_drawn_at_a_scaled_dpi(tmp_path):
    entries = (gallery.Entry("match", "Matching", "Blinn", "n ≈ 4n", (gallery.lobe_figure("plot_exponent_match", "fig"),)),)
    small = gallery.build_gallery(tmp_path / "small", scale=0.25, entries=entries)
    large = gallery.build_gallery(tmp_path / "large", scale=0.5, entries=entries)
    size = lambda report: gallery._png_size(report.outdir / gallery.image_files(entries[0])[0])  # noqa: E731
    assert small.rendered == ["match"] and size(small)[0] < size(large)[0]
    assert gallery.build_gallery(tmp_path / "small", scale=0.25, entries=entries).skipped == ["match"]


# --- the CLI ---------------------------------------------------------------------------------

def test_cli_gallery_reports_bad_options_on_one_line(tmp_path):
    from typer.testing import CliRunner

    from inei.cli import app

    result = CliRunner().invoke(app, ["gallery", str(tmp_path / "out"), "--only", "nope"])
    assert result.exit_code == 2 and "--only: unknown entry 'nope'" in result.output
    result = CliRunner().invoke(app, ["gallery", str(tmp_path / "out"), "--scale", "-1"])
    assert result.exit_code == 2 and "--scale" in result.output


def test_cli_gallery_builds_the_named_entries(tmp_path, fake_render):
    from typer.testing import CliRunner

    from inei.cli import app

    result = CliRunner().invoke(app, ["gallery", str(tmp_path / "out"), "--scale", "0.1", "--only", "diffuse,no_light"])
    assert result.exit_code == 0, result.output
    assert sorted(fake_render.scenes()) == ["diffuse_only.toml", "no_light.toml"]
    assert (tmp_path / "out" / "index.html").is_file()
    result = CliRunner().invoke(app, ["gallery", str(tmp_path / "out"), "--scale", "0.1", "--only", "diffuse"])
    assert result.exit_code == 0 and "0 rendered, 1 up to date" in result.output


# --- the real gallery, small, in a real browser -------------------------------------------------

@pytest.fixture(scope="module")
def real_gallery(tmp_path_factory):
    """Every entry rendered by the real renderer at a small scale and 1 spp."""
    outdir = tmp_path_factory.mktemp("gallery")
    return gallery.build_gallery(outdir, scale=BROWSER_SCALE, spp=BROWSER_SPP)


@pytest.mark.slow
def test_the_real_gallery_renders_every_entry(real_gallery):
    assert real_gallery.failed == {}
    assert real_gallery.rendered == [entry.id for entry in gallery.ENTRIES]


@pytest.mark.slow
def test_the_gallery_page_opens_in_a_browser_with_every_image_loaded(real_gallery):
    assert CHROMIUM.is_file(), f"{CHROMIUM} is missing: apt-get install chromium (scripts/setup.sh)"
    from playwright.sync_api import sync_playwright  # the test extra; an ImportError fails the test

    outside = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.set_default_timeout(PAGE_TIMEOUT_MS)

            def only_local_files(route):
                if route.request.url.startswith("file://"):
                    route.continue_()
                else:
                    outside.append(route.request.url)
                    route.abort()

            page.route("**/*", only_local_files)
            page.goto(real_gallery.index.as_uri(), wait_until="load")
            images = page.evaluate("""() => Array.from(document.images, image => ({
                src: image.getAttribute('src'), complete: image.complete, width: image.naturalWidth,
                height: image.naturalHeight}))""")
            entries = page.evaluate("""() => Array.from(document.querySelectorAll('section.entry'), section => ({
                id: section.id,
                title: section.querySelector('h2')?.textContent.trim() ?? '',
                formula: section.querySelector('.formula')?.textContent.trim() ?? '',
                scene: Array.from(section.querySelectorAll('pre.scene'), pre => pre.textContent).join(''),
                images: section.querySelectorAll('img').length}))""")
        finally:
            browser.close()

    assert outside == []
    assert len(images) == sum(len(entry.images) for entry in gallery.ENTRIES)
    broken = [image["src"] for image in images if not (image["complete"] and image["width"] > 0 and image["height"] > 0)]
    assert broken == []
    assert [entry["id"] for entry in entries] == [entry.id for entry in gallery.ENTRIES]
    for shown, entry in zip(entries, gallery.ENTRIES):
        assert shown["title"] == entry.title and shown["formula"] == entry.formula
        assert shown["images"] == len(entry.images)
        has_scene = any(isinstance(image, gallery.SceneImage) for image in entry.images)
        assert ("[camera]" in shown["scene"]) == has_scene, entry.id


@pytest.mark.slow
def test_the_real_gallery_second_run_renders_nothing(real_gallery):
    report = gallery.build_gallery(real_gallery.outdir, scale=BROWSER_SCALE, spp=BROWSER_SPP)
    assert report.rendered == [] and report.skipped == real_gallery.rendered


@pytest.mark.slow
def test_the_real_gallery_renders_only_an_edited_scene_again(real_gallery, tmp_path):
    examples, outdir = tmp_path / "examples", tmp_path / "out"
    shutil.copytree(EXAMPLES, examples)
    shutil.copytree(real_gallery.outdir, outdir)
    before = (outdir / "diffuse" / "00_diffuse_only.png").read_bytes()
    path = examples / "diffuse_only.toml"
    path.write_text(path.read_text().replace("diffuse = [0.8, 0.6, 0.3]", "diffuse = [0.3, 0.6, 0.8]"))
    report = gallery.build_gallery(outdir, scale=BROWSER_SCALE, spp=BROWSER_SPP, examples_dir=examples)
    assert report.rendered == ["diffuse"]
    assert (outdir / "diffuse" / "00_diffuse_only.png").read_bytes() != before


# --- why an entry is out of date -----------------------------------------------------------------

def page_text(outdir) -> str:
    return (outdir / gallery.INDEX_NAME).read_text()


def test_the_page_says_spp_changed_when_only_spp_changed(tmp_path, examples, fake_render):
    outdir = tmp_path / "out"
    build(outdir, examples, scale=0.1)
    build(outdir, examples, scale=0.1, spp=3, only=["diffuse"])
    text = page_text(outdir)
    assert text.count("Out of date (--spp changed (each scene&#x27;s own → 3))") == 2   # colours and matched
    assert "scene files changed" not in text


def test_the_page_names_the_scene_file_that_changed(tmp_path, examples, fake_render):
    outdir = tmp_path / "out"
    build(outdir, examples, scale=0.1)
    path = examples / "light_red.toml"
    path.write_text(path.read_text().replace("shininess = 40", "shininess = 41"))
    build(outdir, examples, scale=0.1, only=["diffuse"])
    assert page_text(outdir).count("Out of date (light_red.toml changed)") == 1


def test_stale_reasons(tmp_path):
    mesh = tmp_path / "tri.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "tri.toml").write_text('[[objects]]\nmesh = "tri.obj"\n')
    entry = gallery.Entry("tri", "t", "t", "f", (gallery.scene("tri.toml", "plain"),))
    before = gallery.entry_dependencies(entry, tmp_path, 1.0, None)
    record = {"key": gallery.dependencies_key(before), "dependencies": before}
    assert gallery.stale_reason(record, before) is None
    assert gallery.stale_reason({**record, "key": None}, before) == "its render was interrupted"
    assert gallery.stale_reason({"key": "old"}, before) == "it was rendered by an older gallery"
    assert gallery.stale_reason(record, gallery.entry_dependencies(entry, tmp_path, 0.5, 16)) == \
        "--scale changed (1.0 → 0.5); --spp changed (each scene's own → 16)"
    mesh.write_text(mesh.read_text() + "\n")
    assert gallery.stale_reason(record, gallery.entry_dependencies(entry, tmp_path, 1.0, None)) == \
        "tri.obj (used by tri.toml) changed"
    with_overrides = gallery.Entry("tri", "t", "t", "f", (gallery.scene("tri.toml", "plain", specular="phong"),))
    mesh.write_text(mesh.read_text().rstrip("\n") + "\n")
    record["dependencies"]["images"][0][1]["references"] = \
        gallery.entry_dependencies(entry, tmp_path, 1.0, None)["images"][0][1]["references"]
    record["key"] = gallery.dependencies_key(record["dependencies"])
    assert gallery.stale_reason(record, gallery.entry_dependencies(with_overrides, tmp_path, 1.0, None)) == \
        "the overrides of 'plain' changed"
