"""The explorer's test rig: a folder of small scenes, the server on a free loopback port, Debian's chromium."""
from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
SERVER_START_SECONDS = 30

SPHERES = """
title = "Two spheres on a floor"

[camera]
position = [0, 1.5, 6]
look_at = [0, 0.3, 0]
fov = 35
resolution = [160, 120]

[render]
global_ambient = 0.05

[materials.red]
diffuse = [0.7, 0.15, 0.1]
specular = 0.6
shininess = 40

[materials.floor]
diffuse = 0.6

[[lights]]
type = "point"
position = [2, 3, 4]
ambient = 0.1
attenuation = [1.0, 0.1, 0.0]

[[lights]]
type = "spot"
position = [-2, 3, 2]
direction = [1, -1.5, -1]
spot_cutoff = 35
spot_exponent = 4
diffuse = [0.3, 0.3, 0.6]
specular = 0.3

[[objects]]
primitive = "sphere"
material = "red"
translate = [-0.8, 0.5, 0]
radius = 0.7

[[objects]]
primitive = "sphere"
material = "red"
translate = [0.9, 0.5, 0]
radius = 0.6

[[objects]]
primitive = "plane"
material = "floor"
size = 8
"""

BAD_MESH = """
[camera]
resolution = [64, 48]

[[lights]]
type = "point"
position = [2, 3, 4]

[[objects]]
mesh = "meshes/missing.obj"
"""


def write_scenes(folder: Path) -> Path:
    """The explorer tests' folder: a small scene, one naming a missing mesh, one in a subfolder."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "spheres.toml").write_text(SPHERES, encoding="utf-8")
    (folder / "bad_mesh.toml").write_text(BAD_MESH, encoding="utf-8")
    (folder / "more").mkdir(exist_ok=True)
    (folder / "more" / "spheres_copy.toml").write_text(SPHERES, encoding="utf-8")
    return folder


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class ServerThread:
    """The explorer served by uvicorn in a thread of the test process (stopped by :meth:`stop`)."""

    def __init__(self, folder: Path, scene: str | None = None, **bounds):
        from inei.web.protocol import Bounds
        from inei.web.server import Served, make_server

        self.port = free_port()
        self.server = make_server(Served(folder, scene), "127.0.0.1", self.port, Bounds(**bounds))
        self.thread = threading.Thread(target=self.server.run, daemon=True)
        self.url = f"http://127.0.0.1:{self.port}"

    def start(self) -> "ServerThread":
        self.thread.start()
        deadline = time.monotonic() + SERVER_START_SECONDS
        while not self.server.started:
            assert time.monotonic() < deadline, "the explorer did not start"
            assert self.thread.is_alive(), "the explorer's thread ended"
            time.sleep(0.05)
        return self

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=10)


@pytest.fixture(scope="module")
def scene_folder(tmp_path_factory) -> Path:
    return write_scenes(tmp_path_factory.mktemp("served"))


@pytest.fixture(scope="module")
def explorer(scene_folder):
    server = ServerThread(scene_folder, "spheres.toml").start()
    yield server
    server.stop()


@pytest.fixture(scope="module")
def browser():
    assert CHROMIUM.is_file(), f"{CHROMIUM} is missing: apt-get install chromium (scripts/setup.sh)"
    from playwright.sync_api import sync_playwright  # the test extra; an ImportError fails the test

    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield launched
        launched.close()
