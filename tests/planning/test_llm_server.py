"""The OpenAI backend against a real OpenAI-compatible server: ``python -m llama_cpp.server``.

The server runs SmolLM2-135M on 127.0.0.1 for the test session. It does not accept
``response_format`` of type ``json_schema`` (HTTP 422), so the backend steps down to
``json_object`` with the schema, which this server compiles into a grammar.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator

import pytest

from covillm.catalog import load_catalog
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import Plan

pytest.importorskip("llama_cpp")
pytest.importorskip("llama_cpp.server.app")  # the [server] extra (uvicorn, fastapi, ...)
pytestmark = [pytest.mark.llm, pytest.mark.slow]

from covillm.planning.llm.embedded import default_model_path  # noqa: E402
from covillm.planning.llm.openai_backend import OpenAIBackend  # noqa: E402
from covillm.planning.llm_planner import LLMPlanner  # noqa: E402

CATALOG = load_catalog()
START_TIMEOUT_S = 90.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="session")
def llama_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, str]]:
    """``(base_url, model id)`` of a llama.cpp server started for this session."""
    port = _free_port()
    log_path = tmp_path_factory.mktemp("llama_server") / "server.log"
    log = log_path.open("wb")  # a file, not a pipe: the server logs ~200 kB at start
    proc = subprocess.Popen(
        [sys.executable, "-m", "llama_cpp.server", "--model", str(default_model_path()),
         "--host", "127.0.0.1", "--port", str(port), "--n_ctx", "4096"],
        stdout=log, stderr=subprocess.STDOUT,
    )
    base = f"http://127.0.0.1:{port}/v1"
    deadline = time.monotonic() + START_TIMEOUT_S
    model = None
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            try:
                with urllib.request.urlopen(f"{base}/models", timeout=1) as resp:
                    model = json.load(resp)["data"][0]["id"]
                    break
            except OSError:
                time.sleep(0.3)
        if model is None:
            tail = log_path.read_bytes()[-300:].decode(errors="replace")
            pytest.fail(f"llama_cpp.server did not come up on port {port}: {tail}")
        yield base, model
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


def scene() -> DetectionsFile:
    k = {"width": 640, "height": 480, "fx": 384.0, "fy": 384.0, "ppx": 320.0, "ppy": 240.0}
    dets = [
        {"id": 1, "pixel": [120, 250], "depth_m": 0.38, "area_px": 350, "bbox_px": [22, 22]},
        {"id": 2, "pixel": [330, 230], "depth_m": 0.35, "area_px": 90, "bbox_px": [12, 8]},
        {"id": 3, "pixel": [520, 240], "depth_m": 0.38, "area_px": 2600, "bbox_px": [62, 62]},
    ]
    return DetectionsFile.model_validate({
        "frame": {"intrinsics": k, "depth_scale": 0.001, "surface_depth_m": 0.40},
        "detections": dets,
    })


EXPECTED = {
    "assemble the big gear on the right, then the small gear on the left":
        [("big gear", 3), ("small gear", 1)],
}


@pytest.mark.parametrize("words", list(EXPECTED))
def test_server_gives_a_validated_plan_or_a_refusal(
    llama_server: tuple[str, str], words: str
) -> None:
    base, model = llama_server
    # max_tokens bounds a rambling 135M model on a slow shared machine
    backend = OpenAIBackend(model=model, base_url=base, timeout_s=240, max_tokens=160)
    planner = LLMPlanner(backend, CATALOG, retries=1)
    out = planner.plan(scene(), [words])
    assert backend.mode == "json_object"  # the server rejected json_schema, the ladder stepped down
    assert planner.calls and all(c.mode == "json_object" for c in planner.calls)
    assert out.attempts == len(planner.calls)
    assert out.prompt_tokens == sum(c.prompt_tokens for c in planner.calls) > 300
    assert out.completion_tokens == sum(c.completion_tokens for c in planner.calls) > 0
    assert out.latency_s >= sum(c.latency_s for c in planner.calls) > 0
    for call in planner.calls:  # the server's grammar held: every reply is JSON
        assert isinstance(call.parsed, dict)
    if isinstance(out.result, Plan):  # the guard: an ok plan is the right plan
        assert [(s.component, s.detection_id) for s in out.result.steps] == EXPECTED[words]
    else:
        assert out.result.question
