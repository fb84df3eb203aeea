"""The explorer's web application: the page, its static files, and one WebSocket per page.

Each WebSocket has its own :class:`~inei.web.session.ExplorerSession`. Its messages are
collected while a frame renders and handed to the session together, so a page that sends
faster than frames render sees the newest state next, never a queue of stale frames.

All rendering happens on one thread shared by every page (the parallel kernels then
never run from two threads at once); pages take turns a step at a time, so a long path
trace refines one pass per turn and other pages stay responsive. A step that fails, or a
message that is malformed, oversized or hostile, is answered with an error on its own page
and changes nothing else.

A page may connect only from the explorer's own origin, and requests must name a host the
server serves (checks against cross-site WebSockets and DNS rebinding).
"""
from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import struct
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Optional
from urllib.parse import urlsplit

from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from .protocol import Bounds
from .session import ExplorerSession, dumps, scene_list

STATIC = Path(__file__).parent / "static"
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1", "[::1]")
POLICY_VIOLATION = 1008
TRY_AGAIN_LATER = 1013
log = logging.getLogger("inei.web")


def binary(header: dict, payload: bytes) -> bytes:
    """A binary reply: 4-byte little-endian header length, the JSON header, the payload."""
    encoded = json.dumps(header, allow_nan=False).encode("utf-8")
    return struct.pack("<I", len(encoded)) + encoded + payload


def origin_allowed(origin: Optional[str], host: Optional[str]) -> bool:
    """A WebSocket may come from a page the explorer served (same host and port), or from no page at all."""
    if origin is None:
        return True          # not a browser page (tests, scripts): the host check still applies
    return host is not None and urlsplit(origin).netloc == host


def create_app(folder, bounds: Bounds = Bounds(), default_scene: Optional[str] = None,
               allowed_hosts: tuple = LOOPBACK_HOSTS) -> Starlette:
    """The explorer application serving ``folder``; ``default_scene`` (relative to it) opens first."""
    folder = Path(folder).resolve()
    render_thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="inei-render")
    sessions: set = set()

    async def index(request):
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def no_icon(request):
        return Response(status_code=204)

    async def scenes(request):
        listed = scene_list(folder)
        listed["default"] = default_scene
        return JSONResponse(listed)

    async def socket(websocket: WebSocket):
        if not origin_allowed(websocket.headers.get("origin"), websocket.headers.get("host")):
            await websocket.close(code=POLICY_VIOLATION)
            return
        await websocket.accept()
        if len(sessions) >= bounds.max_sessions:
            await websocket.send_text(dumps({"type": "error", "message": f"the explorer serves at most "
                                                                         f"{bounds.max_sessions} pages at once"}))
            await websocket.close(code=TRY_AGAIN_LATER)
            return
        session = ExplorerSession(folder, bounds)
        sessions.add(session)
        try:
            await _serve_page(websocket, session, render_thread)
        finally:
            sessions.discard(session)

    @contextlib.asynccontextmanager
    async def lifespan(app):
        yield
        render_thread.shutdown(wait=False, cancel_futures=True)

    routes = [Route("/", index), Route("/api/scenes", scenes), Route("/favicon.ico", no_icon), WebSocketRoute("/ws", socket),
              Mount("/static", StaticFiles(directory=STATIC), name="static")]
    middleware = [Middleware(TrustedHostMiddleware, allowed_hosts=list(allowed_hosts))]
    return Starlette(routes=routes, middleware=middleware, lifespan=lifespan)


async def _serve_page(websocket: WebSocket, session: ExplorerSession, render_thread: ThreadPoolExecutor) -> None:
    """Read the page's messages as they come; step the session whenever there are some (or it refines)."""
    loop = asyncio.get_running_loop()
    inbox: list = []
    arrived, drained = asyncio.Event(), asyncio.Event()

    async def read():
        while True:
            while len(inbox) >= session.bounds.max_pending_messages:   # a flood waits: the socket pushes back
                drained.clear()
                await drained.wait()
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
            inbox.append(message.get("text") if message.get("text") is not None else message.get("bytes"))
            arrived.set()

    reader = asyncio.create_task(read())
    try:
        while not reader.done():
            if not inbox and not session.refining:
                waiting = asyncio.create_task(arrived.wait())
                await asyncio.wait({reader, waiting}, return_when=asyncio.FIRST_COMPLETED)
                waiting.cancel()
                if reader.done():
                    break
            arrived.clear()
            batch = inbox[:]
            del inbox[:]
            drained.set()
            replies = await loop.run_in_executor(render_thread, session.step, batch)
            for reply in replies:
                if isinstance(reply, tuple):
                    await websocket.send_bytes(binary(*reply))
                else:
                    await websocket.send_text(dumps(reply))
    except WebSocketDisconnect:
        pass
    except Exception:   # the page went away mid-send, or its socket broke: only this page ends
        log.debug("inei serve: a page's socket ended", exc_info=True)
    finally:
        reader.cancel()
        with contextlib.suppress(BaseException):
            await reader
