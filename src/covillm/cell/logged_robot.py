"""A Robot wrapper that writes every command and its result to the run's ``commands.jsonl``."""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from covillm.cell.records import RunRecord
from covillm.robot.base import Robot


class LoggedRobot(Robot):
    """Delegates to ``inner``; logs ``{t, command, args, result or error, duration_s}``."""

    def __init__(self, inner: Robot, record: RunRecord) -> None:
        self.inner = inner
        self.record = record

    def _call(self, command: str, fn: Any, *args: Any) -> Any:
        t0 = time.perf_counter()
        entry: dict[str, Any] = {"t": time.time(), "command": command, "args": list(args)}
        try:
            result = fn(*args)
        except BaseException as exc:
            entry.update(error=f"{type(exc).__name__}: {exc}", duration_s=time.perf_counter() - t0)
            self.record.append("commands.jsonl", entry)
            raise
        entry.update(result=result, duration_s=time.perf_counter() - t0)
        self.record.append("commands.jsonl", entry)
        return result

    def connect(self) -> None:
        self._call("connect", self.inner.connect)

    def disconnect(self) -> None:
        self._call("disconnect", self.inner.disconnect)

    def flange_pose(self) -> NDArray[np.float64]:
        result: NDArray[np.float64] = self._call("flange_pose", self.inner.flange_pose)
        return result

    def move_to(self, T_base_flange: NDArray[np.float64], speed: float | None = None) -> None:
        self._call("move_to", self.inner.move_to, np.asarray(T_base_flange), speed)

    def set_gripper(self, width: float) -> None:
        self._call("set_gripper", self.inner.set_gripper, width)

    def gripper_width(self) -> float:
        width: float = self._call("gripper_width", self.inner.gripper_width)
        return width

    def stop(self) -> None:
        self._call("stop", self.inner.stop)
