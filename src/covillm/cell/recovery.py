"""On start: close the runs of processes that died, and make sure the arm is not still moving.

A process killed mid-motion (SIGKILL, power loss of the PC) cannot stop the arm itself, and the
controller may still hold commands it queued. So when :func:`~covillm.cell.records.recover` finds
such a run, the next start stops the arm (``Robot.stop()``, which on the xArm clears its queue)
and connects again before anything moves.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from covillm.cell.records import recover
from covillm.robot.base import Robot


def recover_and_stop(runs: str | Path, robot: Robot) -> list[dict[str, Any]]:
    """Mark dead runs ``interrupted``; if there were any, stop and reconnect ``robot``
    (connected or not). Returns the interrupted runs' index rows."""
    found = recover(runs)
    if found:
        robot.connect()
        robot.stop()
        robot.connect()
    return found
