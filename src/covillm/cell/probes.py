"""Camera and Robot wrappers that report every frame and command to the loop as events.

They keep the loop free of file writing: the run record (:mod:`covillm.cell.recorder`) turns the
:class:`~covillm.cell.events.Command` events into ``commands.jsonl`` and the
:class:`~covillm.cell.events.FrameRead` events into ``recording.db3``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pyrealsense2 as rs
from numpy.typing import NDArray

from covillm.camera.base import Camera, ColourFrame
from covillm.cell.events import Command, Event, FrameRead
from covillm.geometry.intrinsics import Intrinsics
from covillm.robot.base import Robot

Emit = Callable[[Event], None]


class EventRobot(Robot):
    """Delegates to ``inner``; after each command returns (or raises) emits a
    :class:`Command` with its arguments, result or error, and duration (s)."""

    def __init__(self, inner: Robot, emit: Emit) -> None:
        self.inner = inner
        self.emit = emit

    def _call(self, command: str, fn: Callable[..., Any], *args: Any) -> Any:
        t0 = time.perf_counter()
        try:
            result = fn(*args)
        except BaseException as exc:
            self.emit(
                Command(
                    command=command,
                    args=args,
                    error=f"{type(exc).__name__}: {exc}",
                    duration_s=time.perf_counter() - t0,
                )
            )
            raise
        self.emit(
            Command(command=command, args=args, result=result, duration_s=time.perf_counter() - t0)
        )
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

    def check_pose(self, T_base_flange: NDArray[np.float64]) -> object:
        return self.inner.check_pose(T_base_flange)  # no motion: not a command

    def verify_limits(self) -> str:
        return self.inner.verify_limits()


class EventCamera(Camera):
    """Delegates to ``inner``; emits a :class:`FrameRead` for every raw frame handed out."""

    def __init__(self, inner: Camera, emit: Emit) -> None:
        self.inner = inner
        self.emit = emit
        self.frames = 0

    def start(self) -> None:
        self.inner.start()

    def stop(self) -> None:
        self.inner.stop()

    @property
    def intrinsics(self) -> Intrinsics:
        return self.inner.intrinsics

    def read_colour(self, aligned: bool = False) -> ColourFrame | None:
        return self.inner.read_colour(aligned)

    def read(self) -> rs.depth_frame:
        frame = self.inner.read()
        self.emit(FrameRead(frame=frame, index=self.frames, intrinsics=self.inner.intrinsics))
        self.frames += 1
        return frame
