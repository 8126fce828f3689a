"""Re-plan a recorded run from its stored frames and words.

The raw burst (``recording.db3``) is played back through the same librealsense filters,
localized with the flange pose stored at capture time, and the operator's stored messages go to
a planner — the run's own or another, to compare planners on identical inputs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from covillm.camera.recording import RecordingCamera
from covillm.config import CellConfig
from covillm.errors import InputError
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain
from covillm.perception.detections import DetectionsFile
from covillm.perception.localize import localize
from covillm.planning.plan import Plan
from covillm.planning.planner import Planner, PlanOutcome


@dataclass
class Replay:
    detections: DetectionsFile
    messages: list[str]
    outcome: PlanOutcome
    recorded_plan: Plan | None

    @property
    def same_plan(self) -> bool:
        return (
            self.recorded_plan is not None
            and isinstance(self.outcome.result, Plan)
            and [(s.component, s.detection_id) for s in self.outcome.result.steps]
            == [(s.component, s.detection_id) for s in self.recorded_plan.steps]
        )


def _read_json(path: Path) -> object:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"run folder lacks {path.name}: {path}") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path} is not valid JSON: {exc}") from exc


def operator_messages(run: Path) -> list[str]:
    path = run / "words.jsonl"
    if not path.exists():
        raise InputError(f"run folder lacks words.jsonl (no operator words recorded): {run}")
    out = []
    for line in path.read_text().splitlines():
        entry = json.loads(line)
        if entry.get("role") == "operator":
            out.append(str(entry["text"]))
    if not out:
        raise InputError(f"{path} holds no operator message")
    return out


def replay(run: str | Path, planner: Planner, config: CellConfig) -> Replay:
    run = Path(run)
    if not run.is_dir():
        raise InputError(f"no run folder at {run}")
    recording = run / "recording.db3"
    if not recording.exists():
        raise InputError(f"run folder lacks recording.db3: {run}")
    T_base_flange = np.asarray(_read_json(run / "flange_pose.json"), dtype=float)
    camera = RecordingCamera(recording, timeout_s=config.camera.timeout_s)
    with camera:
        frame = capture(
            camera, FilterChain.from_settings(config.filters), config.camera.burst, T_base_flange
        )
    loc = localize(frame, config.localization, config.extrinsic.T_flange_camera)
    detections = loc.to_file()
    messages = operator_messages(run)
    outcome = planner.plan(detections, messages)
    plan_path = run / "plan.json"
    recorded = Plan.model_validate(_read_json(plan_path)) if plan_path.exists() else None
    return Replay(detections, messages, outcome, recorded)
