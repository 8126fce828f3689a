"""Plan schemas: what a planner (rules or LLM) answers, and the validated plan the cell executes.

A model never gives coordinates: it names, per assembly step, a catalog component and the id of the
detection it is. Pick positions are looked up from the localization afterwards.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field


class ReplyStep(BaseModel):
    """One step as a planner proposes it: which detection is which component."""

    model_config = ConfigDict(extra="forbid")

    component: str
    detection_id: int


class PlannerReply(BaseModel):
    """The structured answer every planner backend produces (the LLMs' JSON schema).

    ``status="ok"``: ``steps`` in assembly order, ``question`` empty.
    ``status="clarify"``: ``steps`` empty, ``question`` asks the operator something specific.
    """

    model_config = ConfigDict(extra="forbid")

    status: Literal["ok", "clarify"]
    steps: list[ReplyStep]
    question: str


class PlanStep(BaseModel):
    """A validated, executable step."""

    model_config = ConfigDict(extra="forbid")

    step: int = Field(ge=1)
    component: str
    detection_id: int = Field(ge=1)
    target: str = Field(description="slot name on the task board (catalog)")
    pick_base_m: tuple[float, float, float] | None = None


class Plan(BaseModel):
    model_config = ConfigDict(extra="forbid")

    status: Literal["ok"] = "ok"
    steps: list[PlanStep]


class Clarify(BaseModel):
    model_config = ConfigDict(extra="forbid")

    status: Literal["clarify"] = "clarify"
    question: str


PlanResult = Plan | Clarify
