"""The console's shared state and its fan-out to every open page.

One :class:`Hub` per server. The loop's thread (through the listener) and the request handlers
``publish`` small JSON messages; the hub folds each into one state snapshot (so a page opened
late, or a second tab, sees the same state at once) and hands it to every connected page's queue
on the server's event loop (``call_soon_threadsafe``: publishing never blocks the loop's thread),
as ``{"kind": "update", "msg": …, "state": the new snapshot}``: a page only ever draws a snapshot.
Images (overlay, camera, 3D view) are kept as PNG bytes beside the snapshot, each with a version
number that the pages use to reload them.
"""

from __future__ import annotations

import asyncio
import copy
import threading
from dataclasses import dataclass
from typing import Any

Message = dict[str, Any]


def empty_state() -> dict[str, Any]:
    """The snapshot before any run: no scan, no chat, no plan."""
    return {
        "run_id": None,
        "state": "idle",
        "step": None,
        "running": False,
        "waiting": None,
        "stage": None,
        "chat": [],
        "detections": [],
        "plan": None,
        "steps": [],
        "finished": None,
        "images": {},
        "notice": None,
    }


@dataclass
class _Client:
    loop: asyncio.AbstractEventLoop
    queue: asyncio.Queue[Message]


class Hub:
    """Thread-safe state snapshot + broadcast. Message kinds and how they fold into the state:

    ``reset`` (a new run: clears everything but ``run_id``), ``state`` (the loop's state and its
    plan step), ``waiting``/``stage``/``notice`` (set one key), ``say`` (append to ``chat``),
    ``detections``, ``plan`` (set), ``step`` (append to ``steps``), ``finished`` (set,
    ``running`` false), ``image`` (bump the version of one image).
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._state = empty_state()
        self._images: dict[str, bytes] = {}
        self._clients: list[_Client] = []

    # -- state ----------------------------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        with self._lock:
            return copy.deepcopy(self._state)

    def image(self, name: str) -> bytes | None:
        with self._lock:
            return self._images.get(name)

    def put_image(self, name: str, png: bytes) -> None:
        with self._lock:
            self._images[name] = png
            version = self._state["images"].get(name, 0) + 1
        self.publish({"kind": "image", "name": name, "version": version})

    def publish(self, msg: Message) -> None:
        with self._lock:
            _fold(self._state, msg)
            update = {"kind": "update", "msg": msg, "state": copy.deepcopy(self._state)}
            clients = list(self._clients)
        for c in clients:
            try:
                c.loop.call_soon_threadsafe(c.queue.put_nowait, update)
            except RuntimeError:  # that page's event loop is closed
                self.detach(c.queue)

    # -- pages ----------------------------------------------------------------------------------
    def attach(self) -> tuple[asyncio.Queue[Message], dict[str, Any]]:
        """A queue for one page (call from the server's event loop) and the snapshot it starts
        from; every message published after the snapshot lands in the queue."""
        queue: asyncio.Queue[Message] = asyncio.Queue()
        with self._lock:
            self._clients.append(_Client(asyncio.get_running_loop(), queue))
            return queue, copy.deepcopy(self._state)

    def detach(self, queue: asyncio.Queue[Message]) -> None:
        with self._lock:
            self._clients = [c for c in self._clients if c.queue is not queue]

    @property
    def pages(self) -> int:
        with self._lock:
            return len(self._clients)


def _fold(state: dict[str, Any], msg: Message) -> None:
    kind = msg["kind"]
    if kind == "reset":
        images = state["images"]
        state.clear()
        state.update(empty_state(), run_id=msg.get("run_id"), running=True, images=images)
    elif kind in ("state", "waiting", "stage", "notice"):
        state[kind] = msg["value"]
        if kind == "state":
            state["step"] = msg.get("step")
    elif kind == "say":
        state["chat"].append({"role": msg["role"], "text": msg["text"]})
    elif kind == "detections":
        state["detections"] = msg["detections"]
    elif kind == "plan":
        state["plan"] = msg["plan"]
    elif kind == "step":
        state["steps"].append(msg["step"])
    elif kind == "finished":
        state["finished"] = msg["finished"]
        state["running"] = False
        state["waiting"] = None
    elif kind == "image":
        state["images"][msg["name"]] = msg["version"]
