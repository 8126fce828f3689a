"""Plan schemas: what a planner (rules or LLM) answers, and the validated plan the cell executes.

A model never gives coordinates: it names, per assembly step, a catalog component and the id of the
detection it is. Pick positions are looked up from the localization afterwards.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field


class ReplyStep(BaseModel):
    """One step as a planner proposes it: which detection is which component (``said``,
    optional: the name the operator's instruction uses for it at this point of the order)."""

    model_config = ConfigDict(extra="forbid")

    said: str = ""
    component: str
    detection_id: int


class ReplyPart(BaseModel):
    """One association with its evidence: ``said`` quotes the operator's words about the part,
    ``where`` is a location phrase of the localization list for that detection (or ``"id N"``),
    so the checker can verify it."""

    model_config = ConfigDict(extra="forbid")

    said: str = ""
    component: str
    where: str
    detection_id: int


class PlannerReply(BaseModel):
    """The structured answer every planner backend produces (the LLMs' JSON schema).

    ``status="ok"``: ``steps`` in assembly order, ``question`` empty.
    ``status="clarify"``: ``steps`` empty, ``question`` asks the operator something specific.
    ``parts`` (optional, written first): which detection is which component and why, in the
    order the operator describes them; the fine-tuned local model writes it so that each id is a
    look-up of a phrase it just wrote, and the checker holds the steps to it. Its steps then
    also carry ``said``, copied in turn from the instruction, so the order is a copy too.
    """

    model_config = ConfigDict(extra="forbid")

    parts: list[ReplyPart] = []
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
    """A validated plan. ``review`` is empty when the rules grounder understood every word;
    otherwise the plan rests on the planner's own reading, and ``review`` says which words it
    mapped to which part, for the operator to approve."""

    model_config = ConfigDict(extra="forbid")

    status: Literal["ok"] = "ok"
    steps: list[PlanStep]
    review: list[str] = []


class Clarify(BaseModel):
    model_config = ConfigDict(extra="forbid")

    status: Literal["clarify"] = "clarify"
    question: str


PlanResult = Plan | Clarify
