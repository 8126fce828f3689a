"""A Camera wrapper that records every raw frame it hands out to a ``.db3`` file.

The loop reads through it, so the run folder keeps the exact burst the plan was made from, and
``covillm replay`` can play it back through the same filters.
"""

from __future__ import annotations

from pathlib import Path

import pyrealsense2 as rs

from covillm.camera.base import Camera, ColourFrame
from covillm.camera.recording import RecordingWriter
from covillm.geometry.intrinsics import Intrinsics


class RecordedCamera(Camera):
    def __init__(self, inner: Camera, path: str | Path) -> None:
        self.inner = inner
        self.path = Path(path)
        self._writer: RecordingWriter | None = None

    def start(self) -> None:
        self.inner.start()

    def stop(self) -> None:
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()
        self.inner.stop()

    @property
    def intrinsics(self) -> Intrinsics:
        return self.inner.intrinsics

    def read_colour(self, aligned: bool = False) -> ColourFrame | None:
        return self.inner.read_colour(aligned)

    def read(self) -> rs.depth_frame:
        frame = self.inner.read()
        if self._writer is None:
            self._writer = RecordingWriter(self.path, self.inner.intrinsics)
        self._writer.write(frame)
        return frame
