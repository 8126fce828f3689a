"""OpenAI backend: the request it builds (no network), the missing key, and a server that hangs."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator

import pytest

from covillm.catalog import load_catalog
from covillm.config import PlannerSettings
from covillm.perception.detections import DetectionsFile
from covillm.planning.llm.base import LLMTimeoutError, LLMUnavailableError
from covillm.planning.llm.openai_backend import OpenAIBackend, build_request, response_format
from covillm.planning.llm_planner import LLMPlanner, make_llm_planner
from covillm.planning.plan import Clarify
from covillm.planning.planner import PlanningError, make_planner
from covillm.planning.prompt import build_messages, reply_schema

CATALOG = load_catalog()


def scene() -> DetectionsFile:
    k = {"width": 640, "height": 480, "fx": 384.0, "fy": 384.0, "ppx": 320.0, "ppy": 240.0}
    dets = [
        {"id": 1, "pixel": [150, 240], "depth_m": 0.38, "area_px": 2000, "bbox_px": [62, 62]},
        {"id": 2, "pixel": [450, 240], "depth_m": 0.35, "area_px": 60, "bbox_px": [8, 8]},
    ]
    return DetectionsFile.model_validate({
        "frame": {"intrinsics": k, "depth_scale": 0.001, "surface_depth_m": 0.40},
        "detections": dets,
    })


def test_build_request_uses_strict_structured_outputs() -> None:
    msgs = build_messages(scene(), ["the big gear is on the left, assemble it"], CATALOG)
    schema = reply_schema([1, 2], CATALOG)
    req = build_request("gpt-4.1-mini", msgs, schema)
    assert req["model"] == "gpt-4.1-mini"
    assert req["messages"] == msgs
    assert req["temperature"] == 0.0
    rf = req["response_format"]
    assert rf["type"] == "json_schema"
    assert rf["json_schema"]["strict"] is True
    assert rf["json_schema"]["name"] == "planner_reply"
    sent = rf["json_schema"]["schema"]
    item = sent["properties"]["steps"]["items"]["properties"]
    assert item["detection_id"]["enum"] == [1, 2]
    assert item["component"]["enum"] == CATALOG.names()
    assert sent["additionalProperties"] is False
    assert set(sent["required"]) == {"status", "steps", "question"}


def test_build_request_fine_tuned_model_and_fallback_modes() -> None:
    msgs = build_messages(scene(), ["assemble the big gear"], CATALOG)
    schema = reply_schema([1, 2], CATALOG)
    ft = build_request("ft:gpt-4.1-mini-2025-04-14:org::abc123", msgs, schema)
    assert ft["model"].startswith("ft:")
    obj = build_request("smollm2", msgs, schema, mode="json_object")
    assert obj["response_format"] == {"type": "json_object", "schema": schema}
    assert '"detection_id":{"type":"integer","enum":[1,2]}' in obj["messages"][0]["content"]
    plain = build_request("smollm2", msgs, schema, mode="prompt")
    assert "response_format" not in plain
    assert plain["messages"][0]["content"].startswith(msgs[0]["content"])
    assert "JSON schema" in plain["messages"][0]["content"]
    assert plain["messages"][1] == msgs[1]
    assert msgs[0]["content"] == build_messages(scene(), ["x"], CATALOG)[0]["content"]  # untouched
    assert response_format("prompt", schema) is None


def test_missing_key_is_one_clear_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    with pytest.raises(LLMUnavailableError, match="OPENAI_API_KEY") as info:
        OpenAIBackend()
    assert "\n" not in str(info.value)
    with pytest.raises(PlanningError, match="OPENAI_API_KEY"):
        make_planner("openai", PlannerSettings(planner="openai"), CATALOG)


def test_key_from_environment_and_base_url_without_key(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test")
    backend = OpenAIBackend(model="gpt-4.1")
    assert backend.client.api_key == "sk-test" and backend.model == "gpt-4.1"
    monkeypatch.delenv("OPENAI_API_KEY")
    local = make_llm_planner(
        "auto", PlannerSettings(base_url="http://127.0.0.1:9/v1", openai_model="smollm2"), CATALOG
    )
    assert isinstance(local.backend, OpenAIBackend)
    assert str(local.backend.client.base_url).startswith("http://127.0.0.1:9/v1")


@pytest.fixture
def silent_server() -> Iterator[str]:
    """A TCP socket on 127.0.0.1 that accepts connections and never answers."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    sock.listen(8)
    held: list[socket.socket] = []
    stop = threading.Event()

    def accept() -> None:
        sock.settimeout(0.1)
        while not stop.is_set():
            try:
                conn, _ = sock.accept()
                held.append(conn)
            except OSError:
                continue

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{sock.getsockname()[1]}/v1"
    stop.set()
    thread.join(timeout=2)
    for conn in held:
        conn.close()
    sock.close()


def test_backend_times_out(silent_server: str) -> None:
    backend = OpenAIBackend(model="m", base_url=silent_server, timeout_s=0.5)
    msgs = build_messages(scene(), ["assemble the big gear"], CATALOG)
    t0 = time.perf_counter()
    with pytest.raises(LLMTimeoutError, match=r"did not answer within 0\.5 s"):
        backend.complete(msgs, reply_schema([1, 2], CATALOG), [1, 2])
    assert time.perf_counter() - t0 < 5.0


def test_planner_turns_timeout_into_clarify(silent_server: str) -> None:
    backend = OpenAIBackend(model="m", base_url=silent_server, timeout_s=0.5)
    planner = LLMPlanner(backend, CATALOG, retries=2)
    t0 = time.perf_counter()
    out = planner.plan(scene(), ["the big gear is on the left, assemble it"])
    assert time.perf_counter() - t0 < 5.0  # no retry after a timeout
    assert isinstance(out.result, Clarify) and not out.ok
    assert "timed out" in out.result.question
    assert [f.code for f in out.findings] == ["timeout"]
    assert out.attempts == 1 and planner.calls == []


def test_unreachable_server_is_a_planning_error() -> None:
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    backend = OpenAIBackend(model="m", base_url=f"http://127.0.0.1:{port}/v1", timeout_s=2)
    planner = LLMPlanner(backend, CATALOG)
    with pytest.raises(PlanningError, match="cannot reach"):
        planner.plan(scene(), ["the big gear is on the left, assemble it"])
