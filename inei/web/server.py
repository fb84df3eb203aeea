"""Serving the explorer: what to serve, on which address, and uvicorn.

The explorer listens on 127.0.0.1 unless another address is given together with
``allow_remote`` (``inei serve --host ADDRESS --allow-remote``), and then it warns: anyone who
can reach the address can read the scene files of the served folder and use this machine's
processors. It reads no file outside the served folder.
"""
from __future__ import annotations

import ipaddress
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..errors import InputError
from .app import LOOPBACK_HOSTS, create_app
from .protocol import Bounds

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
MAX_SOCKET_MESSAGE_FACTOR = 4
"""uvicorn closes a WebSocket whose message exceeds this many times the bound; the page is told of smaller ones."""
REMOTE_WARNING = ("the explorer is reachable from other machines at {host}:{port}: anyone who can reach it can read "
                  "the scene files in {folder} and render on this machine")


@dataclass(frozen=True)
class Served:
    """The served folder, and the scene to open first (relative to it), if one was named."""

    folder: Path
    scene: Optional[str] = None


def served(target: Optional[Path], default_folder: Path) -> Served:
    """``inei serve [SCENE|FOLDER]``: a folder, or a scene file and its folder; none: ``default_folder``."""
    if target is None:
        return Served(Path(default_folder).resolve())
    target = Path(target)
    if target.is_dir():
        return Served(target.resolve())
    if target.is_file():
        return Served(target.parent.resolve(), target.name)
    raise InputError(target, "scene", "not found (give a scene file or a folder)")


def is_loopback(host: str) -> bool:
    if host in LOOPBACK_HOSTS:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_address(host: str, port: int, allow_remote: bool) -> Optional[str]:
    """The warning to print for an address other than loopback (``None`` for loopback).

    Raises
    ------
    InputError
        For another address without ``allow_remote``, or a port outside [0, 65535].
    """
    if not 0 <= port <= 65535:
        raise InputError(None, "--port", f"must lie in [0, 65535], got {port}")
    if is_loopback(host):
        return None
    if not allow_remote:
        raise InputError(None, "--host", f"{host} is reachable from other machines: add --allow-remote to mean it")
    return REMOTE_WARNING


def check_port(host: str, port: int) -> None:
    """Refuse, before uvicorn starts, an address that cannot be listened on (a port in use, an unknown host)."""
    import socket

    try:
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        with socket.socket(family, socket.SOCK_STREAM) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            probe.bind((host.strip("[]"), port))
    except OSError as error:
        raise InputError(None, "--port", f"cannot listen on {host}:{port}: {error.strerror or error}") from None


def make_server(target: Served, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, bounds: Bounds = Bounds()):
    """A uvicorn server for the explorer (``server.run()`` serves until Ctrl-C)."""
    import uvicorn

    hosts = LOOPBACK_HOSTS if is_loopback(host) else ("*",)
    app = create_app(target.folder, bounds, target.scene, allowed_hosts=hosts)
    config = uvicorn.Config(app, host=host, port=port, log_level="warning", ws="websockets-sansio",
                            ws_max_size=MAX_SOCKET_MESSAGE_FACTOR * bounds.max_message_bytes,
                            ws_per_message_deflate=False,   # compressing every frame costs more than sending it
                            timeout_graceful_shutdown=2, lifespan="on")
    logging.getLogger("inei.web").setLevel(logging.WARNING)
    return uvicorn.Server(config)
