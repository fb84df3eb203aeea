"""The explorer's interactivity, end to end: an input event in headless Chromium until its frame is painted.

The scene: the teapot on a floor, 8 point lights with attenuation, the local model at 1 spp.
``inei serve`` runs in its own process on a free loopback port; Debian's chromium (through
Playwright) opens the page and the page itself times each input: from the input event's
timestamp to the moment the frame that shows it is committed for painting (a
``requestAnimationFrame`` callback, then one task). Printed, at 512² and 1024²:

- a light-colour slider moved one step with the keyboard (target ≤ 50 ms at 512²),
- a material slider (K_shi) moved the same way (≤ 50 ms),
- a camera orbit by a mouse drag (visibility recomputed; ≤ 100 ms),
- the same at 1024² (targets 2× those: ≤ 100 ms for a slider, ≤ 200 ms for an orbit),
- frames per second while the mouse drags a slider continuously (stale frames are dropped).

Then the load test: 8 WebSocket clients (no browser) each drag a slider at 60 messages per
second for 30 s, each on its own scene state; printed are the median and 99th-percentile
latency from a message to the frame that shows it, the errors (target 0), and the server's
resident memory before the first round and after each (the clients gone: no growth from round to round).

Run: ``python bench/bench_explorer.py [--repeats 30] [--load-seconds 30] [--clients 8] [--load-rounds 2]
[--skip-load]``.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"]
SLIDER_TARGET_MS = 50.0
ORBIT_TARGET_MS = 100.0
LARGE_FACTOR_TARGET = 2.0
START_SECONDS = 600
LIGHT_COUNT = 8
MESSAGES_PER_SECOND = 60


def bench_scene(size: int) -> str:
    lights = []
    for k in range(LIGHT_COUNT):
        angle = 2 * math.pi * k / LIGHT_COUNT
        x, z = 4 * math.cos(angle), 4 * math.sin(angle)
        lights.append(f"""
[[lights]]
type = "point"
position = [{x:.3f}, {2.5 + 0.3 * k:.3f}, {z:.3f}]
diffuse = [{0.2 + 0.05 * k:.2f}, 0.25, {0.6 - 0.05 * k:.2f}]
specular = 0.3
attenuation = [1.0, 0.05, 0.01]
""")
    return f"""title = "Explorer benchmark: teapot, floor, {LIGHT_COUNT} point lights"

[camera]
position = [0, 2.5, 6.5]
look_at = [0, 0.7, 0]
fov = 35
resolution = [{size}, {size}]

[render]
global_ambient = 0.05

[materials.teapot]
diffuse = [0.7, 0.5, 0.3]
specular = 0.6
shininess = 40

[materials.floor]
diffuse = 0.5

[[objects]]
primitive = "teapot"
material = "teapot"

[[objects]]
primitive = "plane"
material = "floor"
size = 10
{"".join(lights)}"""


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def resident_mib(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


class Server:
    """``inei serve FOLDER`` in its own process."""

    def __init__(self, folder: Path):
        self.port = free_port()
        root = Path(__file__).resolve().parents[1]
        env = {**os.environ, "PYTHONPATH": str(root) + os.pathsep + os.environ.get("PYTHONPATH", "")}
        self.process = subprocess.Popen([sys.executable, "-m", "inei", "serve", str(folder), "--port", str(self.port)],
                                        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + START_SECONDS
        while True:
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{self.port}/", timeout=2).read()
                return
            except OSError:
                if self.process.poll() is not None or time.monotonic() > deadline:
                    raise SystemExit(f"inei serve did not start: {self.process.stderr.read()}")
                time.sleep(0.2)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def stop(self):
        self.process.send_signal(2)
        self.process.wait(timeout=30)


def percentile(values, fraction: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(fraction * (len(ordered) - 1))))]


# --- the browser --------------------------------------------------------------------------

def wait_for_frame(page, after_seq: int):
    page.wait_for_function("s => explorer.latencies.some(l => l.seq > s)", arg=after_seq, timeout=120_000)


def timed_inputs(page, act, repeats: int) -> list[float]:
    """Latencies (ms) of ``repeats`` inputs, each waited for before the next."""
    latencies = []
    for _ in range(repeats):
        before = page.evaluate("explorer.lastSeq()")
        act()
        wait_for_frame(page, before)
        latencies.append(page.evaluate("s => explorer.latencies.filter(l => l.seq > s).pop()", before))
    return latencies


def open_scene(page, url: str, scene: str):
    page.goto(url)
    page.wait_for_function("window.explorer && explorer.frames > 0", timeout=START_SECONDS * 1000)
    if page.evaluate("explorer.state.scene") != scene:
        before = page.evaluate("explorer.lastSeq()")
        page.select_option("#scene", label=scene)
        wait_for_frame(page, before)
        page.wait_for_function("s => explorer.state.scene === s", arg=scene)


def browser_figures(url: str, scene: str, repeats: int, warmup: int = 3) -> dict:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1800, "height": 1200})   # 1024² shown 1:1
        open_scene(page, url, scene)
        light_slider = page.locator("#light-controls .group").first.locator("input[type=range][title=R]").nth(1)
        shininess = page.locator("#material-controls .group").first.locator("input[type=range]").nth(9)
        figures = {}
        for name, slider in (("light slider", light_slider), ("material slider", shininess)):
            slider.focus()
            keys = iter(["ArrowLeft", "ArrowRight"] * (repeats + warmup))
            timed_inputs(page, lambda: page.keyboard.press(next(keys)), warmup)
            figures[name] = timed_inputs(page, lambda: page.keyboard.press(next(keys)), repeats)
        box = page.locator("#image").bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] * 0.8
        page.mouse.move(x, y)
        page.mouse.down()
        steps = iter(range(1, 10_000))

        def orbit():
            step = next(steps)
            page.mouse.move(x + 6 * ((step // 20) % 2 * -2 + 1) * (step % 20), y)

        timed_inputs(page, orbit, warmup)
        figures["camera orbit"] = timed_inputs(page, orbit, repeats)
        page.mouse.up()
        # A slider dragged continuously by the mouse for a few seconds.
        light_slider.scroll_into_view_if_needed()
        slider_box = light_slider.bounding_box()
        sx, sy = slider_box["x"] + 2, slider_box["y"] + slider_box["height"] / 2
        page.mouse.move(sx + slider_box["width"] / 2, sy)
        page.mouse.down()
        frames_before = page.evaluate("explorer.frames")
        started = time.perf_counter()
        moves = 0
        while time.perf_counter() - started < 4.0:
            moves += 1
            page.mouse.move(sx + slider_box["width"] * (0.2 + 0.6 * ((moves % 100) / 100)), sy)
        seconds = time.perf_counter() - started
        page.mouse.up()
        figures["drag fps"] = (page.evaluate("explorer.frames") - frames_before) / seconds
        figures["drag moves per second"] = moves / seconds
        browser.close()
    return figures


# --- the load test -----------------------------------------------------------------------

async def load_client(url: str, scene: str, seconds: float, index: int) -> dict:
    import websockets

    latencies, errors, sent, frames = [], 0, {}, 0
    async with websockets.connect(url.replace("http", "ws") + "/ws", max_size=2**26) as socket:
        await socket.send(json.dumps({"type": "open", "scene": scene, "seq": 1}))
        seq = 1
        stop = time.perf_counter() + seconds

        async def receive():
            nonlocal errors, frames
            async for message in socket:
                if isinstance(message, str):
                    errors += json.loads(message).get("type") == "error"
                    continue
                length = int.from_bytes(message[:4], "little")
                header = json.loads(message[4:4 + length])
                if header["type"] == "frame":
                    frames += 1
                    now = time.perf_counter()
                    for s in [s for s in sent if s <= header["seq"]]:
                        latencies.append((now - sent.pop(s)) * 1e3)

        reader = asyncio.create_task(receive())
        await asyncio.sleep(2.0)       # the first frame
        while time.perf_counter() < stop:
            seq += 1
            value = 0.2 + 0.6 * ((seq + 7 * index) % 50) / 50
            sent[seq] = time.perf_counter()
            await socket.send(json.dumps({"type": "set", "path": ["lights", index % LIGHT_COUNT, "diffuse"],
                                          "value": [value, 0.3, 0.4], "seq": seq}))
            await asyncio.sleep(1.0 / MESSAGES_PER_SECOND)
        await asyncio.sleep(2.0)       # the last frames
        reader.cancel()
    return {"latencies": latencies, "errors": errors, "messages": seq - 1, "frames": frames}


async def load_test(url: str, scene: str, clients: int, seconds: float) -> list:
    return await asyncio.gather(*(load_client(url, scene, seconds, k) for k in range(clients)),
                                return_exceptions=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--load-seconds", type=float, default=30.0)
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--load-rounds", type=int, default=2)
    parser.add_argument("--skip-load", action="store_true")
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="inei-bench-explorer-") as folder:
        folder = Path(folder)
        for size in (512, 1024):
            (folder / f"bench_{size}.toml").write_text(bench_scene(size), encoding="utf-8")
        server = Server(folder)
        try:
            results = {size: browser_figures(server.url, f"bench_{size}.toml", arguments.repeats) for size in (512, 1024)}
            print(f"explorer, input event -> frame painted (headless chromium, {LIGHT_COUNT} lights, local model, 1 spp); "
                  f"median / p95 of {arguments.repeats}")
            for name, target in (("light slider", SLIDER_TARGET_MS), ("material slider", SLIDER_TARGET_MS),
                                 ("camera orbit", ORBIT_TARGET_MS)):
                small, large = ([entry["ms"] for entry in results[size][name]] for size in (512, 1024))
                print(f"  {name:16s} 512²: {statistics.median(small):6.1f} / {percentile(small, 0.95):6.1f} ms "
                      f"(target ≤ {target:.0f})   1024²: {statistics.median(large):6.1f} / {percentile(large, 0.95):6.1f} ms "
                      f"(target ≤ {LARGE_FACTOR_TARGET * target:.0f}; {statistics.median(large) / statistics.median(small):.2f}× 512²)")
            print("  where the time goes (medians): the server's step / the frame reaching the page / painted")
            for name in ("light slider", "material slider", "camera orbit"):
                parts = []
                for size in (512, 1024):
                    entries = results[size][name]
                    parts.append(f"{size}²: " + " / ".join(f"{statistics.median(e[key] for e in entries):5.1f}"
                                                           for key in ("render_ms", "arrived_ms", "ms")) + " ms")
                print(f"  {name:16s} " + "   ".join(parts))
            for size in (512, 1024):
                print(f"  slider dragged by the mouse, {size}²: {results[size]['drag fps']:.1f} frames/s painted "
                      f"({results[size]['drag moves per second']:.0f} pointer moves/s)")
            if not arguments.skip_load:
                memory = [resident_mib(server.process.pid)]
                print(f"load test: {arguments.clients} clients, each dragging a slider at {MESSAGES_PER_SECOND} "
                      f"messages/s for {arguments.load_seconds:.0f} s (512², {LIGHT_COUNT} lights), "
                      f"{arguments.load_rounds} rounds")
                for round_ in range(arguments.load_rounds):
                    outcomes = asyncio.run(load_test(server.url, "bench_512.toml", arguments.clients,
                                                     arguments.load_seconds))
                    memory.append(resident_mib(server.process.pid))
                    failed = [o for o in outcomes if isinstance(o, BaseException)]
                    done = [o for o in outcomes if not isinstance(o, BaseException)]
                    latencies = [ms for o in done for ms in o["latencies"]]
                    errors = sum(o["errors"] for o in done) + len(failed)
                    frames = sum(o["frames"] for o in done)
                    print(f"  round {round_ + 1}: {sum(o['messages'] for o in done)} messages, {frames} frames "
                          f"({frames / arguments.clients / arguments.load_seconds:.1f} per client per second), "
                          f"latency median {statistics.median(latencies):.0f} ms, p99 {percentile(latencies, 0.99):.0f} ms, "
                          f"errors {errors}")
                print("  server memory (MiB): " + ", ".join(f"{m:.0f}" for m in memory)
                      + " (before, and after each round's clients left)")
        finally:
            server.stop()


if __name__ == "__main__":
    main()
