"""The application's guards, through Starlette's test client: origins, hosts, static files, hostile messages, pages
that do not share state."""
from __future__ import annotations

import json
import struct

import numpy as np
import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from inei.web.app import create_app
from inei.web.protocol import Bounds

from tests.web.conftest import write_scenes

HOST = "127.0.0.1"
ORIGIN = f"http://{HOST}"


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    folder = write_scenes(tmp_path_factory.mktemp("served"))
    with TestClient(create_app(folder, Bounds(max_message_bytes=4096)), base_url=ORIGIN) as client:
        yield client


def connect(client):
    return client.websocket_connect("/ws", headers={"origin": ORIGIN, "host": HOST})


def reply(socket):
    """The next reply: a dict for JSON, (header, payload) for binary."""
    message = socket.receive()
    if message.get("text") is not None:
        return json.loads(message["text"])
    data = message["bytes"]
    length = struct.unpack("<I", data[:4])[0]
    return json.loads(data[4:4 + length]), data[4 + length:]


def frame(socket) -> np.ndarray:
    while True:
        answer = reply(socket)
        if isinstance(answer, tuple) and answer[0]["type"] == "frame":
            header, payload = answer
            return np.frombuffer(payload, np.uint8).reshape(header["height"], header["width"], 3)
        assert not (isinstance(answer, dict) and answer["type"] == "error"), answer


def opened(socket):
    socket.send_text(json.dumps({"type": "open", "scene": "spheres.toml"}))
    shown = frame(socket)
    assert reply(socket)["type"] == "state"     # after the frame: the page paints first
    return shown


def test_the_page_and_its_files_are_served(client):
    assert "lighting explorer" in client.get("/").text
    assert client.get("/static/explorer.js").status_code == 200
    listed = client.get("/api/scenes").json()
    assert "spheres.toml" in listed["scenes"]


def test_static_files_stay_in_their_folder(client):
    for path in ("/static/%2e%2e/app.py", "/static/..%2fapp.py", "/static/../session.py"):
        assert client.get(path).status_code == 404, path


def test_a_request_naming_another_host_is_refused(client):
    assert client.get("/", headers={"host": "attacker.example"}).status_code == 400


def test_a_websocket_from_another_origin_is_refused(client):
    with pytest.raises(WebSocketDisconnect) as refused:
        with client.websocket_connect("/ws", headers={"origin": "http://attacker.example", "host": HOST}) as socket:
            socket.receive()
    assert refused.value.code == 1008    # policy violation, before the handshake completes


HOSTILE = [
    ("x" * 5000, "message: 5000 characters, over the limit of 4096"),
    ("{not json", "message: not JSON"),
    ("[" * 3000 + "]" * 3000, None),
    ("[1, 2]", None),
    (json.dumps({"type": "format_disk"}), None),
    (json.dumps({"type": "set", "path": ["objects", 0, "mesh"], "value": "/etc/passwd"}), None),
    (json.dumps({"type": "set", "path": ["lights", 0, "position"], "value": [1e308, 0, 0]}), None),
    ('{"type": "set", "path": ["render", "spp"], "value": NaN}', None),
    (json.dumps({"type": "set", "path": ["render", "spp"], "value": 10**100}), None),
    (json.dumps({"type": "explain", "x": 10**9, "y": 0}), None),
    (json.dumps({"type": "camera", "op": "orbit", "dx": "left"}), None),
    (json.dumps({"type": "open", "scene": "../../../../etc/passwd"}), None),
    (json.dumps({"type": "open", "scene": "spheres.toml", "entry": "x" * 100}), None),
]


def test_hostile_messages_are_each_answered_with_an_error_and_the_page_goes_on(client):
    with connect(client) as socket:
        before = opened(socket)
        for message, expected in HOSTILE:
            socket.send_text(message)
            answer = reply(socket)
            assert answer["type"] == "error", (message[:60], answer)
            assert not answer["message"].startswith("internal error"), answer
            if expected is not None:
                assert answer["message"] == expected
        socket.send_bytes(b"\x00\x01")
        assert reply(socket)["message"] == "message: send JSON text messages"
        socket.send_text(json.dumps({"type": "set", "path": ["render", "convention"], "value": "lecture"}))
        assert np.array_equal(frame(socket), before)


def test_two_pages_each_have_their_own_scene_state(client):
    with connect(client) as first, connect(client) as second:
        first_before, second_before = opened(first), opened(second)
        first.send_text(json.dumps({"type": "set", "path": ["lights", 0, "diffuse"], "value": [0, 0, 0]}))
        assert np.any(frame(first) != first_before)
        first.send_text("garbage")
        assert reply(first)["type"] == "error"
        second.send_text(json.dumps({"type": "set", "path": ["render", "two_sided"], "value": False}))
        assert np.array_equal(frame(second), second_before)


def test_a_page_that_leaves_mid_frame_does_not_stop_the_others(client):
    with connect(client) as staying:
        before = opened(staying)
        with connect(client) as leaving:
            leaving.send_text(json.dumps({"type": "open", "scene": "spheres.toml"}))
        staying.send_text(json.dumps({"type": "set", "path": ["render", "two_sided"], "value": False}))
        assert np.array_equal(frame(staying), before)
