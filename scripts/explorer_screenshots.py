"""The explorer's screenshots in docs/images/: ``python scripts/explorer_screenshots.py``.

Serves the examples with ``inei serve`` (its own process, a free loopback port) and drives
Debian's chromium through Playwright into the states docs/explorer.md shows.
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
from bench_explorer import CHROMIUM, CHROMIUM_ARGS, Server, open_scene, wait_for_frame  # noqa: E402

IMAGES = ROOT / "docs" / "images"
VIEWPORT = {"width": 1500, "height": 860}
PATH_SAMPLES = 24


def choose(page, selector: str, label: str) -> None:
    before = page.evaluate("explorer.lastSeq()")
    page.select_option(selector, label=label)
    wait_for_frame(page, before)


def main():
    from playwright.sync_api import sync_playwright

    IMAGES.mkdir(parents=True, exist_ok=True)
    server = Server(ROOT / "inei" / "examples")
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport=VIEWPORT)
            open_scene(page, server.url, "phong_vs_blinn.toml")
            box = page.locator("#image").bounding_box()
            page.evaluate("explorer.explained = null")
            page.mouse.click(box["x"] + box["width"] * 0.30, box["y"] + box["height"] * 0.38)
            page.wait_for_function("explorer.explained !== null")
            page.screenshot(path=IMAGES / "explorer-explain.png")
            choose(page, "#view-split", "Phong | Blinn")
            page.screenshot(path=IMAGES / "explorer-split.png")
            open_scene(page, server.url, "light_spot.toml")
            choose(page, "#view-mode", "C_spot (heat map)")
            page.screenshot(path=IMAGES / "explorer-spot.png")
            open_scene(page, server.url, "cornell_box.toml")
            page.wait_for_function(f"explorer.header.sides[0].samples >= {PATH_SAMPLES}", timeout=600_000)
            page.screenshot(path=IMAGES / "explorer-path.png")
            browser.close()
    finally:
        server.stop()
    print(f"wrote {', '.join(p.name for p in sorted(IMAGES.glob('explorer-*.png')))} to {IMAGES}")


if __name__ == "__main__":
    main()
