"""The console's HTTP and websocket routes, in-process (Starlette's TestClient), on the twin."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from covillm.console.app import create_app, needs_token
from covillm.console.session import ConsoleSession
from covillm.twin.success import part_in_slot
from tests.console.helpers import (
    PARTS,
    end_run,
    operator_messages,
    say_until_plan,
    twin_session,
    wait_for,
)


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory):
    s = twin_session(tmp_path_factory.mktemp("runs"))
    yield s
    end_run(s)


@pytest.fixture(scope="module")
def client(session: ConsoleSession) -> TestClient:
    with TestClient(create_app(session)) as c:
        yield c


def test_only_the_loopback_binds_without_a_token() -> None:
    assert not needs_token("127.0.0.1") and not needs_token("localhost")
    assert needs_token("0.0.0.0") and needs_token("192.168.1.20")


def test_without_the_token_every_request_gets_403(session: ConsoleSession) -> None:
    with TestClient(create_app(session, token="s3cret")) as c:
        assert c.get("/").status_code == 403
        assert c.get("/?token=wrong").status_code == 403
        assert c.post("/api/estop").status_code == 403
        assert c.get("/api/state", headers={"X-CoViLLM-Token": "nope"}).status_code == 403
        page = c.get("/?token=s3cret")
        assert page.status_code == 200 and "E-STOP" in page.text
        assert c.get("/api/state", headers={"X-CoViLLM-Token": "s3cret"}).status_code == 200
        assert c.get("/api/state").status_code == 200  # the page's cookie carries it now
        c.cookies.clear()
        with pytest.raises(WebSocketDisconnect), c.websocket_connect("/ws") as ws:
            ws.receive_json()
        with c.websocket_connect("/ws?token=s3cret") as ws:
            assert ws.receive_json()["kind"] == "snapshot"


def test_the_page_and_its_assets_are_served(client: TestClient) -> None:
    page = client.get("/")
    assert page.status_code == 200
    for needed in ('id="estop"', 'id="overlay"', 'id="approve"', 'id="reject"', 'id="chat"',
                   'id="view3d"', 'id="history"'):
        assert needed in page.text
    assert "WebSocket" in client.get("/static/console.js").text
    assert client.get("/static/../app.py").status_code == 404
    assert client.get("/img/overlay.png").status_code in (200, 404)


def test_actions_without_a_waiting_run_are_refused_in_one_line(client: TestClient) -> None:
    for path, body in (("/api/say", {"text": "the gear"}), ("/api/approve", None)):
        r = client.post(path, json=body)
        assert r.status_code == 409 and "no run" in r.json()["error"]
    assert client.post("/api/say", content=b"{not json").status_code in (409, 422)
    assert client.get("/api/runs/not-a-run").status_code == 409


@pytest.mark.slow
def test_reject_moves_nothing_and_the_run_says_so(
    client: TestClient, session: ConsoleSession
) -> None:
    run_id = client.post("/api/start").json()["run_id"]
    snap = wait_for(session, "words")
    assert len(snap["detections"]) == len(PARTS)
    assert client.get("/img/overlay.png").headers["content-type"] == "image/png"
    snap = say_until_plan(session, operator_messages(session))
    card = snap["plan"]["steps"]
    assert [s["component"] for s in card] == PARTS
    for s in card:
        assert s["detection_id"] in {d["id"] for d in snap["detections"]}
        assert len(s["pick_mm"]) == 3 and s["target"] and s["words"]
    arm = session.handle.twin.robot
    steps_before, q_before = arm.step_count, arm.q.copy()
    assert client.post("/api/reject").status_code == 200
    result = session.wait(60)
    assert result is not None and result.status == "rejected"
    assert arm.step_count == steps_before and (arm.q == q_before).all()
    assert not any(part_in_slot(session.handle.twin.scene, p) for p in PARTS)
    row = client.get("/api/runs").json()[0]
    assert row["run_id"] == run_id and row["status"] == "rejected"


@pytest.mark.slow
def test_a_question_is_asked_back_answered_and_planned_then_estop_ends_the_run(
    client: TestClient, session: ConsoleSession
) -> None:
    client.post("/api/start")
    wait_for(session, "words")
    words = operator_messages(session)
    with client.websocket_connect("/ws") as ws:
        assert ws.receive_json()["kind"] == "snapshot"
        ws.send_json({"action": "say", "text": "assemble them all"})
        snap = wait_for(session, "answer")
        assert snap["chat"][-1]["role"] == "planner" and "parts" in snap["chat"][-1]["text"]
        ws.send_json({"action": "say", "text": " ".join(words)})
        snap = wait_for(session, "approve")
        assert [s["component"] for s in snap["plan"]["steps"]] == PARTS
        ws.send_json({"action": "estop"})
        result = session.wait(60)
    assert result is not None and result.status == "stopped" and result.steps_done == 0
    assert session.last_stop["t_stop_returned"] >= session.last_stop["t_stop_called"]
    roles = [m["role"] for m in session.hub.snapshot()["chat"]]
    assert roles[:3] == ["operator", "planner", "operator"]


@pytest.mark.slow
def test_history_shows_each_run_and_replans_it(client: TestClient, session: ConsoleSession) -> None:
    runs = client.get("/api/runs").json()
    assert len(runs) >= 1
    rejected = next(r for r in runs if r["status"] == "rejected")
    detail = client.get(f"/api/runs/{rejected['run_id']}").json()
    assert detail["result"]["status"] == "rejected" and detail["overlay"]
    assert detail["plan"]["steps"] and any(w["role"] == "operator" for w in detail["words"])
    assert client.get(f"/api/runs/{rejected['run_id']}/overlay.png").status_code == 200
    again = client.post(f"/api/runs/{rejected['run_id']}/replay").json()
    assert again["result"]["status"] == "ok" and again["same_as_recorded"] is True
    db = sqlite3.connect(Path(session.runs) / "index.sqlite")
    statuses = {s for (s,) in db.execute("SELECT status FROM runs")}
    assert {"rejected", "stopped"} <= statuses
    json.dumps(detail)  # what the page gets is JSON all through
