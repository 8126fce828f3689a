"""A video of the twin at work: frames of :class:`~covillm.twin.view.CellView` taken as the
physics runs, written with imageio (MP4 through imageio-ffmpeg's bundled ffmpeg, or a GIF).

Frames are sampled in simulated time: one every ``speed / fps`` simulated seconds, so the video
plays ``speed`` times faster than the simulated motion (MP4: 10 fps at 3x; GIF: 5 fps at 6x, drawn
``gif_width`` px wide, to stay light for a README).
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import Any

import cv2
import numpy as np

from covillm.errors import InputError
from covillm.twin.arm import TwinArm
from covillm.twin.view import CellView


class TwinVideo:
    """Attach to a :class:`TwinArm` (``with TwinVideo(arm, path):``); a frame every
    ``speed / fps`` simulated seconds of its motions, plus one at the start and the end."""

    def __init__(
        self,
        arm: TwinArm,
        path: str | Path,
        fps: int | None = None,
        speed: float | None = None,
        size: tuple[int, int] = (480, 360),
        gif_width: int = 280,
    ) -> None:
        self.arm, self.path = arm, Path(path)
        if self.path.suffix.lower() not in (".mp4", ".gif"):
            raise InputError(f"--video must end in .mp4 or .gif, got {self.path.name}")
        gif = self.path.suffix.lower() == ".gif"
        self.fps = fps or (5 if gif else 10)
        self.speed = speed or (6.0 if gif else 3.0)
        self.dt = self.speed / self.fps
        self.gif_width = gif_width
        self.view = CellView(arm.scene.model, arm.scene.data, size=size)
        self.frames = 0
        self._next = 0.0
        self._writer: Any = None

    def __enter__(self) -> TwinVideo:
        import imageio.v2 as imageio

        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.path.suffix.lower() == ".gif":
                self._writer = imageio.get_writer(self.path, mode="I", duration=1000 / self.fps,
                                                  loop=0)
            else:
                self._writer = imageio.get_writer(self.path, fps=self.fps, codec="libx264",
                                                  quality=6, macro_block_size=8)
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot write video {self.path}: {exc}") from exc
        self.grab()
        self._next = self.arm.sim_time + self.dt
        self.arm.on_tick.append(self._tick)
        return self

    def _tick(self) -> None:
        if self.arm.sim_time >= self._next:
            self._next += self.dt
            self.grab()

    def grab(self) -> None:
        rgb = self.view.render()[:, :, ::-1]
        if self.path.suffix.lower() == ".gif":
            h = round(rgb.shape[0] * self.gif_width / rgb.shape[1])
            rgb = np.asarray(cv2.resize(rgb, (self.gif_width, h), interpolation=cv2.INTER_AREA))
        self._writer.append_data(np.ascontiguousarray(rgb))
        self.frames += 1

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._tick in self.arm.on_tick:
            self.arm.on_tick.remove(self._tick)
        try:
            self.grab()
        finally:
            self._writer.close()
            self.view.close()
