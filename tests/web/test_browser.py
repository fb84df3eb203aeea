"""The explorer end to end: Debian's chromium, driven by Playwright, on the server in a thread.

Every test works on the page as a person does (sliders, selects, clicks, drags) and reads
what the page shows: the canvas's pixels, the breakdown's text, the error line.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys

import numpy as np
import pytest

from inei.io.images import read_image

from tests.paths import ROOT

pytestmark = pytest.mark.slow   # a browser, a server, and one render from the command line

PAGE_TIMEOUT_MS = 120_000      # the first frame may compile kernels
CLI_TIMEOUT_SECONDS = 600


@pytest.fixture
def page(browser, explorer):
    context = browser.new_context(viewport={"width": 1400, "height": 900}, accept_downloads=True)
    page = context.new_page()
    page.set_default_timeout(PAGE_TIMEOUT_MS)
    failures = []
    page.on("pageerror", lambda error: failures.append(str(error)))
    page.goto(explorer.url)
    page.wait_for_function("window.explorer && explorer.frames > 0 && explorer.state !== null")
    yield page
    context.close()
    assert failures == [], f"the page's script failed: {failures}"


def pixels(page) -> np.ndarray:
    """The canvas as (H, W, 4) uint8."""
    data = page.evaluate("""() => { const c = document.getElementById('image');
        return {w: c.width, h: c.height, d: Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data)}; }""")
    return np.array(data["d"], np.uint8).reshape(data["h"], data["w"], 4)


def frame_after(page, action) -> None:
    """Do ``action`` and wait until a frame that shows it has been painted."""
    before = page.evaluate("explorer.lastSeq()")
    action()
    page.wait_for_function("s => explorer.lastSeq() > s", arg=before)
    target = page.evaluate("explorer.lastSeq()")
    page.wait_for_function("s => explorer.header.seq >= s && explorer.latencies.some(l => l.seq >= s)", arg=target)


def image_point(page, x: float, y: float) -> tuple[float, float]:
    """The screen position of image pixel (x, y)'s centre."""
    box = page.locator("#image").bounding_box()
    width, height = page.evaluate("[document.getElementById('image').width, document.getElementById('image').height]")
    return box["x"] + (x + 0.5) * box["width"] / width, box["y"] + (y + 0.5) * box["height"] / height


def test_moving_a_slider_changes_the_image(page):
    before = pixels(page)
    slider = page.locator("#light-controls .group").first.locator("input[type=range][title=R]").nth(1)   # L_diff, red
    frame_after(page, lambda: slider.press("Home"))     # a key on a focused slider: a real input event
    after = pixels(page)
    assert np.any(after[..., 0] < before[..., 0]), "less red light, yet no pixel less red"
    assert np.array_equal(after[..., 2], before[..., 2]), "only the red channel of one light changed"


def test_the_specular_model_and_the_convention_change_the_image(page):
    specular = page.locator("#render-controls select").nth(1)
    frame_after(page, lambda: specular.select_option(label="Phong"))
    phong = pixels(page)
    frame_after(page, lambda: specular.select_option(label="Blinn-Phong"))
    blinn = pixels(page)
    assert np.any(phong != blinn)
    convention = page.locator("#render-controls select").nth(3)
    frame_after(page, lambda: convention.select_option(label="OpenGL"))
    opengl = pixels(page)
    assert np.any(opengl != blinn)


def test_a_clicked_pixel_is_explained_and_its_total_is_the_pixel_shown(page):
    x, y = 40, 60     # on the left sphere
    page.evaluate("explorer.explained = null")
    page.mouse.click(*image_point(page, x, y))
    page.wait_for_function("explorer.explained !== null")
    text = page.locator("#explain").inner_text()
    assert f"pixel ({x}, {y})" in text and "N·L" in text and "I_spec" in text
    total = [float(v) for v in re.search(r"^pixel = \(([^)]*)\)", text, re.M).group(1).split(",")]
    shown = pixels(page)[y, x, :3].astype(int)
    expected = np.floor(np.clip(total, 0, 1) * 255 + 0.5).astype(int)
    assert np.all(np.abs(shown - expected) <= 1), (shown, expected)
    assert page.locator("#explain-light option").count() == 2
    lobes = page.evaluate("explorer.explained.lobes")
    assert lobes[0] is not None and max(lobes[0]["phong"]) == pytest.approx(1.0, abs=1e-3)


def test_dragging_the_image_orbits_the_camera(page):
    before = pixels(page)
    position = page.evaluate("explorer.state.values.camera.position")

    def drag():
        page.mouse.move(*image_point(page, 80, 60))
        page.mouse.down()
        for step in range(1, 6):
            page.mouse.move(*image_point(page, 80 + 4 * step, 60))
        page.mouse.up()

    frame_after(page, drag)
    page.wait_for_function("p => JSON.stringify(explorer.state.values.camera.position) !== JSON.stringify(p)",
                           arg=position)
    moved = page.evaluate("explorer.state.values.camera.position")
    look_at = np.array(page.evaluate("explorer.state.values.camera.look_at"))
    assert np.linalg.norm(np.array(moved) - look_at) == pytest.approx(np.linalg.norm(np.array(position) - look_at))
    assert np.any(pixels(page) != before)


def test_the_downloaded_scene_renders_from_the_cli_as_the_page_shows_it(page, scene_folder, tmp_path):
    frame_after(page, lambda: page.locator("#render-controls select").nth(1).select_option(label="Phong"))
    frame_after(page, lambda: page.locator("#light-1-on").uncheck())
    frame_after(page, lambda: page.locator("#material-controls input[type=range]").nth(3).press("End"))   # K_diff, red

    def download(button: str):
        with page.expect_download() as info:
            page.locator(button).click()
        return info.value

    scene = download("#download-toml")
    image = download("#download-png")
    # The scene names no files, but a saved scene lives beside the original.
    toml = scene_folder / scene.suggested_filename
    scene.save_as(toml)
    shown = tmp_path / image.suggested_filename
    image.save_as(shown)
    text = toml.read_text(encoding="utf-8")
    assert 'specular = "phong"' in text and text.count("[[lights]]") == 1
    rendered = tmp_path / "cli.png"
    finished = subprocess.run([sys.executable, "-m", "inei", "render", str(toml), "-o", str(rendered)],
                              capture_output=True, text=True, timeout=CLI_TIMEOUT_SECONDS,
                              env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert finished.returncode == 0, finished.stderr
    assert np.array_equal(read_image(rendered), read_image(shown))
    canvas = pixels(page)[..., :3]
    assert np.array_equal(np.floor(read_image(shown) * 255 + 0.5).astype(np.uint8), canvas)


def test_a_scene_naming_a_missing_file_is_a_clear_message_in_the_page(page):
    page.locator("#scene").select_option(label="bad_mesh.toml")
    page.wait_for_selector("#error:not([hidden])")
    assert page.locator("#error").inner_text() == "bad_mesh.toml: objects[0].mesh: file not found: meshes/missing.obj"
    # the page keeps working on the scene it had
    frame_after(page, lambda: page.locator("#render-controls select").nth(3).select_option(label="OpenGL"))


def test_the_path_view_refines_and_shows_its_sample_count(page):
    spp = page.locator("#render-controls input[type=number]").first
    frame_after(page, lambda: (spp.fill("6"), spp.press("Enter")))
    frame_after(page, lambda: page.locator("#render-controls select").first.select_option(label="path"))
    page.wait_for_function("explorer.header.sides[0].samples === 6")
    assert "6/6 spp" in page.locator("#status").inner_text()


def test_a_light_is_added_and_dragged_by_its_ring(page):
    frame_after(page, lambda: page.locator(".add-light button[data-kind=point]").click())
    assert page.locator("#light-controls .group").count() == 3
    frame_after(page, lambda: page.evaluate("explorer.send({type: 'set', path: ['lights', 2, 'position'], "
                                            "value: [0.2, 1.4, 1.5]})"))
    handle = next(h for h in page.evaluate("explorer.header.lights") if h["index"] == 2)
    target = (handle["x"] + 25, handle["y"] + 10)

    def drag():
        page.mouse.move(*image_point(page, handle["x"] - 0.5, handle["y"] - 0.5))
        page.mouse.down()
        for step in range(1, 6):
            page.mouse.move(*image_point(page, handle["x"] - 0.5 + 5 * step, handle["y"] - 0.5 + 2 * step))
        page.mouse.up()

    frame_after(page, drag)
    page.wait_for_function("explorer.header.lights.find(h => h.index === 2).x > " + str(handle["x"] + 20))
    moved = next(h for h in page.evaluate("explorer.header.lights") if h["index"] == 2)
    assert (moved["x"], moved["y"]) == pytest.approx(target, abs=1.5)
    assert page.evaluate("explorer.state.values.camera.position") == [0.0, 1.5, 6.0]   # the camera stayed
