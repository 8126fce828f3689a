"""The console's state snapshot and its fan-out to pages."""

from __future__ import annotations

import asyncio
import threading

from covillm.console.hub import Hub


def test_messages_fold_into_one_snapshot() -> None:
    hub = Hub()
    hub.publish({"kind": "reset", "run_id": "r1"})
    hub.publish({"kind": "state", "value": "execute", "step": 2})
    hub.publish({"kind": "say", "role": "operator", "text": "the gear first"})
    hub.publish({"kind": "step", "step": {"step": 1, "verified": True}})
    snap = hub.snapshot()
    assert snap["run_id"] == "r1" and snap["running"] and snap["state"] == "execute"
    assert snap["step"] == 2
    assert snap["chat"] == [{"role": "operator", "text": "the gear first"}]
    hub.publish({"kind": "finished", "finished": {"status": "stopped"}})
    snap = hub.snapshot()
    assert not snap["running"] and snap["finished"]["status"] == "stopped"
    hub.publish({"kind": "reset", "run_id": "r2"})
    assert hub.snapshot()["chat"] == [] and hub.snapshot()["finished"] is None


def test_images_are_versioned_and_kept_across_runs() -> None:
    hub = Hub()
    hub.put_image("overlay", b"png1")
    hub.put_image("overlay", b"png2")
    assert hub.image("overlay") == b"png2" and hub.snapshot()["images"] == {"overlay": 2}
    hub.publish({"kind": "reset", "run_id": "r"})
    assert hub.snapshot()["images"] == {"overlay": 2}
    assert hub.image("missing") is None


def test_every_page_gets_every_update_published_from_another_thread() -> None:
    hub = Hub()

    async def main() -> list[list[dict]]:
        (q1, s1), (q2, _) = hub.attach(), hub.attach()
        assert s1["state"] == "idle" and hub.pages == 2

        def loop_thread() -> None:
            for k in range(3):
                hub.publish({"kind": "say", "role": "planner", "text": f"q{k}"})

        t = threading.Thread(target=loop_thread)
        t.start()
        t.join()
        got = []
        for q in (q1, q2):
            got.append([await asyncio.wait_for(q.get(), 2) for _ in range(3)])
        hub.detach(q1)
        assert hub.pages == 1
        return got

    pages = asyncio.run(main())
    for updates in pages:
        assert [u["msg"]["text"] for u in updates] == ["q0", "q1", "q2"]
        assert len(updates[-1]["state"]["chat"]) == 3  # each update carries the new snapshot


def test_the_loop_never_imports_the_console() -> None:
    import subprocess
    import sys

    code = (
        "import sys, covillm.cell.loop, covillm.cli.demo\n"
        "print(any(m.startswith('covillm.console') for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
