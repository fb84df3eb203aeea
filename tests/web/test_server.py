"""Serving: the address rules, what is served, and a clean stop on Ctrl-C."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import urllib.request

import pytest
from typer.testing import CliRunner

from inei.cli import app
from inei.errors import InputError
from inei.web.server import REMOTE_WARNING, check_address, served

from tests.paths import ROOT
from tests.web.conftest import free_port, write_scenes

START_SECONDS = 120
STOP_SECONDS = 20


def test_loopback_needs_no_flag():
    for host in ("127.0.0.1", "localhost", "::1", "127.0.0.2"):
        assert check_address(host, 8765, allow_remote=False) is None


def test_another_address_needs_the_flag_and_then_warns():
    with pytest.raises(InputError) as refused:
        check_address("0.0.0.0", 8765, allow_remote=False)
    assert refused.value.line() == "--host: 0.0.0.0 is reachable from other machines: add --allow-remote to mean it"
    assert check_address("0.0.0.0", 8765, allow_remote=True) == REMOTE_WARNING


def test_the_cli_refuses_another_address_without_the_flag():
    result = CliRunner().invoke(app, ["serve", "--host", "0.0.0.0"])
    assert result.exit_code == 2
    assert "--host: 0.0.0.0 is reachable from other machines" in result.output


def test_a_port_out_of_range_is_refused():
    with pytest.raises(InputError):
        check_address("127.0.0.1", 70000, allow_remote=False)


def test_a_port_in_use_is_one_line():
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = CliRunner().invoke(app, ["serve", "--port", str(port)])
    assert result.exit_code == 2
    assert result.output.startswith(f"inei: --port: cannot listen on 127.0.0.1:{port}: ")


def test_what_is_served(tmp_path):
    write_scenes(tmp_path)
    assert served(tmp_path, tmp_path / "x").folder == tmp_path.resolve()
    scene = served(tmp_path / "spheres.toml", tmp_path)
    assert (scene.folder, scene.scene) == (tmp_path.resolve(), "spheres.toml")
    with pytest.raises(InputError):
        served(tmp_path / "nothing.toml", tmp_path)


def test_ctrl_c_stops_the_server_cleanly_with_a_page_connected(tmp_path):
    from websockets.sync.client import connect

    folder = write_scenes(tmp_path / "served")
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    port = free_port()
    env = {**os.environ, "TMPDIR": str(temporary), "PYTHONPATH": str(ROOT)}
    process = subprocess.Popen([sys.executable, "-m", "inei", "serve", str(folder / "spheres.toml"), "--port", str(port)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + START_SECONDS
        while True:
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2).read()
                break
            except OSError:
                assert process.poll() is None, process.communicate()
                assert time.monotonic() < deadline, "the server did not start"
                time.sleep(0.2)
        with connect(f"ws://127.0.0.1:{port}/ws") as socket:
            socket.send('{"type": "open", "scene": "spheres.toml"}')
            socket.send('{"type": "download", "format": "png"}')
            socket.recv(timeout=START_SECONDS)
            process.send_signal(signal.SIGINT)
            _, stderr = process.communicate(timeout=STOP_SECONDS)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 0, stderr
    assert stderr.strip().splitlines()[-1] == "inei: explorer stopped"
    assert list(temporary.iterdir()) == []
