"""Shared test fixtures."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

SHARED = Path(__file__).resolve().parents[2] / "shared"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The project's shared folder (real RealSense frames live in data/realsense)."""
    if not (SHARED / "data" / "realsense").is_dir():
        pytest.skip("shared/data/realsense not found beside the checkout")
    return SHARED
