"""The console end to end in headless chromium: what an operator sees and does at the page.

One twin session and one server for the module; the tests run in order and share them. Each
test leaves a screenshot in docs/img/console_*.png.
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

import pytest

from covillm.console.app import create_app
from covillm.console.session import ConsoleSession
from covillm.twin.success import part_in_slot
from tests.console.browser import Server, chromium, have_chromium, screenshot
from tests.console.helpers import (
    PARTS,
    end_run,
    operator_messages,
    twin_session,
    wait_until,
)

pytestmark = [
    pytest.mark.slow,
    pytest.mark.browser,
    pytest.mark.skipif(
        not have_chromium(),
        reason="needs Debian's chromium and chromium-driver (scripts/setup.sh --all installs them)",
    ),
]

IMG = Path(__file__).resolve().parents[2] / "docs" / "img"


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory):
    s = twin_session(tmp_path_factory.mktemp("runs"), seed=3)
    yield s
    end_run(s)


@pytest.fixture(scope="module")
def server(session: ConsoleSession):
    s = Server(create_app(session))
    yield s
    s.stop()


@pytest.fixture(scope="module")
def driver(tmp_path_factory: pytest.TempPathFactory):
    d = chromium(tmp_path_factory.mktemp("chromium-profile"))
    d.set_page_load_timeout(30)
    yield d
    d.quit()


def by_id(driver, name: str):
    return driver.find_element("id", name)


def page_state(driver) -> tuple[str, str, str]:
    """(loop state, what it waits for, how the run ended) as the page shows them."""
    return tuple(  # type: ignore[return-value]
        driver.execute_script(
            "const s = document.getElementById('status'), r = document.getElementById('result');"
            "return [s.dataset.state, s.dataset.waiting, r.dataset.status || ''];"
        )
    )


def wait_page(driver, waiting: str = "", ended: str = "", timeout: float = 180) -> None:
    def ok() -> bool:
        _, w, r = page_state(driver)
        if ended:
            return r == ended
        if r:
            raise AssertionError(f"the run ended ({r}) before the page waited for {waiting}")
        return w == waiting

    wait_until(ok, timeout, f"the page to show waiting={waiting!r} ended={ended!r}")


def click_start(driver) -> None:
    """Start a run at the page and wait until the page shows the new run (not the last one)."""
    before = by_id(driver, "status").get_attribute("data-run")
    by_id(driver, "start").click()
    wait_until(lambda: by_id(driver, "status").get_attribute("data-run") not in (before, "", None),
               60, "the new run on the page")


def type_words(driver, text: str) -> None:
    box = by_id(driver, "say-text")
    box.clear()
    box.send_keys(text)
    by_id(driver, "say-send").click()


def start_and_plan(driver, session: ConsoleSession, server: Server) -> list[str]:
    """Start a run at the page, type the words (answering questions), wait for the plan."""
    click_start(driver)
    wait_page(driver, "words")
    messages = operator_messages(session)
    pending = list(messages)
    type_words(driver, pending.pop(0))
    while True:
        wait_until(lambda: page_state(driver)[1] in ("approve", "answer"), 120, "plan or question")
        if page_state(driver)[1] == "approve":
            return messages
        type_words(driver, pending.pop(0))


def plan_rows(driver) -> list[str]:
    return [r.text for r in driver.find_elements("css selector", "#plan-table tr.plan-step")]


def test_the_page_shows_the_overlay_with_as_many_ids_as_the_scan_found(
    driver, server: Server, session: ConsoleSession
) -> None:
    driver.get(server.url)
    assert by_id(driver, "estop").is_displayed()
    click_start(driver)
    wait_page(driver, "words")
    found = json.loads((session.record.folder / "detections.json").read_text())["detections"]
    assert len(found) == len(PARTS)
    wait_until(
        lambda: driver.execute_script(
            "const i = document.getElementById('overlay');"
            "return i.complete && i.naturalWidth > 0 && i.src.includes('overlay');"
        ),
        30, "the overlay image",
    )
    ids = [e.get_attribute("data-id") for e in driver.find_elements("css selector", "#ids .det")]
    assert sorted(int(i) for i in ids) == sorted(d["id"] for d in found)
    screenshot(driver, IMG / "console_overlay.png")


def test_words_plan_approve_and_the_twin_assembles_case2_a_second_tab_sees_it(
    driver, server: Server, session: ConsoleSession
) -> None:
    pending = operator_messages(session)
    type_words(driver, pending.pop(0))
    while page_state(driver)[1] != "approve":
        wait_until(lambda: page_state(driver)[1] in ("approve", "answer"), 120, "plan or question")
        if page_state(driver)[1] == "answer":
            type_words(driver, pending.pop(0))
    rows = plan_rows(driver)
    assert len(rows) == len(PARTS)
    for row, part in zip(rows, PARTS, strict=True):
        assert part in row and "#" in row and "“" in row  # the part, its id, the words
    screenshot(driver, IMG / "console_plan.png")
    first = driver.current_window_handle
    driver.switch_to.new_window("tab")
    driver.get(server.url)
    wait_until(lambda: len(plan_rows(driver)) == len(PARTS), 30, "the plan in the second tab")
    assert page_state(driver)[1] == "approve"
    chat = [e.text for e in driver.find_elements("css selector", "#chat li")]
    assert chat and chat[0].startswith("operator:")
    screenshot(driver, IMG / "console_second_tab.png")
    driver.switch_to.window(first)
    by_id(driver, "approve").click()
    wait_page(driver, ended="success", timeout=400)
    steps = driver.find_elements("css selector", "#steps li")
    marks = [e.get_attribute("data-verified") for e in steps]
    assert marks == ["true"] * len(PARTS)
    assert all(part_in_slot(session.handle.twin.scene, p) for p in PARTS)
    screenshot(driver, IMG / "console_assembled.png")
    driver.switch_to.window(driver.window_handles[-1])
    wait_page(driver, ended="success", timeout=30)  # the second tab saw it too
    driver.close()
    driver.switch_to.window(first)


def test_reject_moves_nothing(driver, server: Server, session: ConsoleSession) -> None:
    start_and_plan(driver, session, server)
    arm = session.handle.twin.robot
    steps, q = arm.step_count, arm.q.copy()
    by_id(driver, "reject").click()
    wait_page(driver, ended="rejected", timeout=60)
    assert arm.step_count == steps and (arm.q == q).all()
    assert not any(part_in_slot(session.handle.twin.scene, p) for p in PARTS)
    screenshot(driver, IMG / "console_rejected.png")


def test_estop_during_step_2_stops_at_once_and_the_run_is_kept_as_stopped(
    driver, server: Server, session: ConsoleSession
) -> None:
    start_and_plan(driver, session, server)
    by_id(driver, "approve").click()
    wait_until(
        lambda: (s := session.hub.snapshot())["state"] == "execute" and s["step"] == 2, 300,
        "step 2",
    )
    time.sleep(0.5)  # the arm is on its way to step 2's part
    by_id(driver, "estop").click()
    wait_page(driver, ended="stopped", timeout=60)
    stop = session.last_stop
    arm = session.handle.twin.robot
    steps_at_stop = arm.step_count
    result = session.wait(30)
    assert result is not None and result.status == "stopped" and result.steps_done == 1
    scene = session.handle.twin.scene
    assert part_in_slot(scene, PARTS[0]) and not part_in_slot(scene, PARTS[1])
    assert arm.step_count == steps_at_stop  # nothing stepped the physics after the stop
    commands = [json.loads(x) for x in (session.record.folder / "commands.jsonl").read_text()
                .splitlines()]
    after = commands[[c["command"] for c in commands].index("stop") + 1 :]
    moves = ("move_to", "set_gripper")
    assert not [c for c in after if c["command"] in moves and c.get("error") is None]
    db = sqlite3.connect(session.runs / "index.sqlite")
    (status, done) = db.execute(
        "SELECT status, steps_done FROM runs WHERE run_id = ?", (session.record.run_id,)
    ).fetchone()
    assert (status, done) == ("stopped", 1)
    assert stop["click_to_stop_s"] < 0.5, stop  # the bench reports the latency properly
    screenshot(driver, IMG / "console_estop.png")


def test_a_question_is_asked_back_answered_in_the_chat_then_planned(
    driver, server: Server, session: ConsoleSession
) -> None:
    click_start(driver)
    wait_page(driver, "words")
    type_words(driver, "assemble them all")
    wait_page(driver, "answer")
    question = driver.find_elements("css selector", "#chat li.planner")[-1].text
    assert question.startswith("planner:") and "parts" in question
    type_words(driver, " ".join(operator_messages(session)))
    wait_page(driver, "approve")
    assert len(plan_rows(driver)) == len(PARTS)
    screenshot(driver, IMG / "console_question.png")
    by_id(driver, "reject").click()
    wait_page(driver, ended="rejected", timeout=60)


def test_history_lists_the_runs_and_replans_one(driver, server: Server) -> None:
    driver.get(server.url)
    wait_until(lambda: len(driver.find_elements("css selector", "#history tbody tr")) >= 4, 30,
               "the history")
    rows = driver.find_elements("css selector", "#history tbody tr")
    success = next(r for r in rows if "success" in r.text)
    success.find_element("css selector", "button.replan").click()
    wait_until(lambda: "same as recorded: true" in by_id(driver, "run-detail").text, 120,
               "the re-plan")
    success.find_element("css selector", "button.show").click()
    wait_until(lambda: "timings" in by_id(driver, "run-detail").text, 30, "the run's details")
    screenshot(driver, IMG / "console_history.png")


def test_a_wrong_token_gets_403(driver, session: ConsoleSession) -> None:
    guarded = Server(create_app(session, token="right-token"))
    try:
        driver.get(guarded.url + "?token=wrong")
        assert "forbidden" in driver.find_element("tag name", "body").text
        screenshot(driver, IMG / "console_403.png")
        driver.get(guarded.url + "?token=right-token")
        assert by_id(driver, "estop").is_displayed()
        wait_until(lambda: page_state(driver)[0], 10, "the page's state over the websocket")
    finally:
        guarded.stop()
