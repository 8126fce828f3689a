"""The console's web server: FastAPI routes and one websocket per page.

Routes (every one behind the token check when a token is set)::

    GET  /                      the page (static/index.html, console.js, console.css)
    GET  /api/state             the hub's snapshot
    GET  /img/{name}.png        camera, overlay, view3d (the latest of each)
    POST /api/start             a new run (scan → localize → words …)
    POST /api/say {"text"}      the operator's words or answer
    POST /api/approve, /api/reject
    POST /api/estop             Robot.stop() at once; the run ends "stopped"
    GET  /api/runs, /api/runs/{id}, /api/runs/{id}/overlay.png     history
    POST /api/runs/{id}/replay  re-plan a recorded run (nothing moves)
    WS   /ws                    snapshot, then every hub message; also takes
                                {"action": "estop" | "say" | "approve" | "reject" | "start"}

Security: :func:`serve` binds 127.0.0.1 by default; any other host gets a random token, printed
at start, that each request must carry (``?token=``, header ``X-CoViLLM-Token`` or cookie
``covillm_token``); without it HTTP answers 403 and a websocket handshake is refused (403).
"""

from __future__ import annotations

import asyncio
import hmac
import json
import secrets
from importlib import resources
from typing import Any
from urllib.parse import parse_qs

from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import HTMLResponse, JSONResponse, Response
from starlette.types import ASGIApp, Receive, Scope, Send

from covillm.console.hub import Hub
from covillm.console.operator import ConsoleError
from covillm.console.session import ConsoleSession
from covillm.errors import CovillmError

LOCAL_HOSTS = frozenset({"127.0.0.1", "localhost", "::1"})
TOKEN_HEADER = "x-covillm-token"
TOKEN_COOKIE = "covillm_token"
_STATIC = {"console.js": "text/javascript", "console.css": "text/css"}


def needs_token(host: str) -> bool:
    """Any bind but the loopback interface needs a token."""
    return host not in LOCAL_HOSTS


def new_token() -> str:
    return secrets.token_urlsafe(18)


def _token_of(scope: Scope) -> str | None:
    query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
    if "token" in query:
        return query["token"][0]
    headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
    if TOKEN_HEADER in headers:
        return headers[TOKEN_HEADER]
    for part in headers.get("cookie", "").split(";"):
        name, _, value = part.strip().partition("=")
        if name == TOKEN_COOKIE:
            return value
    return None


class TokenGate:
    """ASGI middleware: with a token set, HTTP requests and websocket handshakes that do not
    carry it get 403 (compared in constant time)."""

    def __init__(self, app: ASGIApp, token: str | None) -> None:
        self.app, self.token = app, token

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if self.token is None or scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        given = _token_of(scope) or ""
        if hmac.compare_digest(given.encode(), self.token.encode()):
            await self.app(scope, receive, send)
            return
        if scope["type"] == "websocket":
            await receive()  # the connect message; closing before accept answers 403
            await send({"type": "websocket.close", "code": 1008})
            return
        body = b'{"error": "forbidden: a valid token is required"}'
        await send({"type": "http.response.start", "status": 403,
                    "headers": [(b"content-type", b"application/json")]})
        await send({"type": "http.response.body", "body": body})


def _static(name: str) -> str:
    return resources.files("covillm.console").joinpath("static").joinpath(name).read_text()


def create_app(session: ConsoleSession, token: str | None = None) -> FastAPI:
    """The console app for ``session``; ``token`` None serves without a token (loopback)."""
    hub: Hub = session.hub
    app = FastAPI(title="CoViLLM console", docs_url=None, redoc_url=None, openapi_url=None)
    app.state.session = session

    @app.exception_handler(CovillmError)
    async def _covillm_error(_: Request, exc: CovillmError) -> JSONResponse:
        return JSONResponse({"error": str(exc)}, status_code=409)

    @app.get("/", response_class=HTMLResponse)
    async def index() -> HTMLResponse:
        response = HTMLResponse(_static("index.html"))
        if token is not None:
            response.set_cookie(TOKEN_COOKIE, token, httponly=True, samesite="strict")
        return response

    @app.get("/static/{name}")
    async def static(name: str) -> Response:
        if name not in _STATIC:
            return JSONResponse({"error": "not found"}, status_code=404)
        return Response(_static(name), media_type=_STATIC[name])

    @app.get("/api/state")
    async def state() -> dict[str, Any]:
        return hub.snapshot()

    @app.get("/img/{name}.png")
    async def image(name: str) -> Response:
        data = hub.image(name)
        if data is None:
            return JSONResponse({"error": f"no {name} image yet"}, status_code=404)
        return Response(data, media_type="image/png", headers={"cache-control": "no-store"})

    @app.post("/api/start")
    async def start() -> dict[str, Any]:
        run_id = await asyncio.to_thread(session.start)
        return {"run_id": run_id}

    @app.post("/api/say")
    async def say(request: Request) -> dict[str, Any]:
        body = await _json(request)
        session.say(str(body.get("text", "")))
        return {"ok": True}

    @app.post("/api/approve")
    async def approve() -> dict[str, Any]:
        session.decide(True)
        return {"ok": True}

    @app.post("/api/reject")
    async def reject() -> dict[str, Any]:
        session.decide(False)
        return {"ok": True}

    @app.post("/api/estop")
    async def estop() -> dict[str, Any]:
        return {"ok": True, **session.estop()}

    @app.get("/api/runs")
    async def runs() -> list[dict[str, Any]]:
        return session.history()

    @app.get("/api/runs/{run_id}")
    async def run(run_id: str) -> dict[str, Any]:
        return session.detail(run_id)

    @app.get("/api/runs/{run_id}/overlay.png")
    async def run_overlay(run_id: str) -> Response:
        path = session.folder(run_id) / "overlay.png"
        if not path.is_file():
            return JSONResponse({"error": "this run has no overlay"}, status_code=404)
        return Response(path.read_bytes(), media_type="image/png")

    @app.post("/api/runs/{run_id}/replay")
    async def replay(run_id: str) -> dict[str, Any]:
        return await asyncio.to_thread(session.replay, run_id)

    @app.websocket("/ws")
    async def ws(socket: WebSocket) -> None:
        await socket.accept()
        queue, snap = hub.attach()
        await socket.send_json({"kind": "snapshot", "state": snap})

        async def forward() -> None:
            while True:
                await socket.send_json(await queue.get())

        sender = asyncio.create_task(forward())
        try:
            while True:
                msg = await socket.receive_json()
                await socket.send_json(await _act(session, msg))
        except (WebSocketDisconnect, json.JSONDecodeError, RuntimeError):
            pass
        finally:
            sender.cancel()
            hub.detach(queue)

    if token is not None:
        app.add_middleware(TokenGate, token=token)
    return app


async def _json(request: Request) -> dict[str, Any]:
    try:
        body = await request.json()
    except json.JSONDecodeError:
        raise ConsoleError("the request body is not JSON") from None
    if not isinstance(body, dict):
        raise ConsoleError("the request body must be a JSON object")
    return body


async def _act(session: ConsoleSession, msg: Any) -> dict[str, Any]:
    """One page action from the websocket; its answer (``ack`` or ``error``)."""
    action = msg.get("action") if isinstance(msg, dict) else None
    try:
        if action == "estop":
            t_click = msg.get("t_click")
            clicked = float(t_click) if isinstance(t_click, int | float) else None
            return {"kind": "ack", "action": action, **session.estop(clicked)}
        if action == "say":
            session.say(str(msg.get("text", "")))
        elif action in ("approve", "reject"):
            session.decide(action == "approve")
        elif action == "start":
            return {"kind": "ack", "action": action,
                    "run_id": await asyncio.to_thread(session.start)}
        else:
            return {"kind": "error", "error": f"unknown action {action!r}"}
    except CovillmError as exc:
        return {"kind": "error", "action": action, "error": str(exc)}
    return {"kind": "ack", "action": action}
