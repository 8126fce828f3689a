"""E-stop latency of the console on the twin: click → ``Robot.stop()``.

    python bench/estop.py [--trials 3]

One console server (uvicorn, 127.0.0.1) on the MuJoCo twin, Case 2 Product 1. Each trial starts
a run, types the generated operator words, approves the plan, and while the arm is moving in step
``1 + trial % 3`` sends the page's e-stop message over the page's websocket, stamped with the
client's clock (``Date.now()`` in the page, ``time.time()`` here; one machine, one clock). The
server's e-stop handler calls ``Robot.stop()`` and stamps that call. Printed per trial:

- click → stop: from the client's send to the call of ``Robot.stop()`` (the target: < 100 ms);
- request → stop: from the handler's start to the call (the server's own share);
- stop → run closed: until the loop has ended the run as "stopped" (the arm held, the record
  written).

The numbers are medians and maxima over the trials of this one run, on this machine while other
jobs share it; the arm is moving (the loop thread stepping the physics) at every click.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT / "src", ROOT):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

from websockets.sync.client import connect  # noqa: E402

from covillm.console.app import create_app  # noqa: E402
from tests.console.browser import Server  # noqa: E402
from tests.console.helpers import (  # noqa: E402
    end_run,
    operator_messages,
    say_until_plan,
    twin_session,
    wait_for,
    wait_until,
)


def trial(server: Server, session, step: int) -> dict[str, float]:
    session.start()
    wait_for(session, "words")
    say_until_plan(session, operator_messages(session))
    session.decide(True)
    wait_until(
        lambda: (s := session.hub.snapshot())["state"] == "execute" and s["step"] == step,
        600, f"step {step}",
    )
    time.sleep(random.uniform(0.2, 1.0))  # somewhere in the step's motion
    with connect(f"ws://127.0.0.1:{server.port}/ws") as ws:  # a page opened just now
        json.loads(ws.recv())  # its snapshot
        ws.send(json.dumps({"action": "estop", "t_click": time.time() * 1000}))
        while True:
            msg = json.loads(ws.recv())
            if msg.get("kind") == "ack" and msg.get("action") == "estop":
                break
    result = session.wait(120)
    t_closed = time.perf_counter()
    assert result is not None and result.status == "stopped", result
    return {
        "click_to_stop_s": msg["click_to_stop_s"],
        "request_to_stop_s": msg["t_stop_called"] - msg["t_request"],
        "stop_to_closed_s": t_closed - msg["t_stop_returned"],
        "steps_done": result.steps_done,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--trials", type=int, default=3, help="runs, each stopped once")
    args = ap.parse_args()
    random.seed(0)
    with tempfile.TemporaryDirectory() as runs:
        session = twin_session(Path(runs), seed=11)
        server = Server(create_app(session))
        try:
            rows = []
            for k in range(args.trials):
                r = trial(server, session, 1 + k % 3)
                rows.append(r)
                print(f"trial {k + 1}: e-stop in step {1 + k % 3}: click → stop "
                      f"{r['click_to_stop_s'] * 1000:6.2f} ms, request → stop "
                      f"{r['request_to_stop_s'] * 1000:6.3f} ms, stop → run closed "
                      f"{r['stop_to_closed_s'] * 1000:7.1f} ms ({r['steps_done']} steps kept)")
        finally:
            end_run(session)
            server.stop()
    for key, label in (("click_to_stop_s", "click → Robot.stop()"),
                       ("request_to_stop_s", "request → Robot.stop()"),
                       ("stop_to_closed_s", "Robot.stop() → run closed")):
        vals = [r[key] * 1000 for r in rows]
        print(f"{label:<26} median {statistics.median(vals):7.2f} ms   max {max(vals):7.2f} ms")
    worst = max(r["click_to_stop_s"] for r in rows) * 1000
    print(f"target click → stop < 100 ms: worst {worst:.2f} ms = {worst / 100:.2f}x the target")
    return 0 if worst < 100 else 1


if __name__ == "__main__":
    sys.exit(main())
