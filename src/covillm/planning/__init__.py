"""Planning: planner replies → validated, executable plans (or a question for the operator)."""

from covillm.planning.plan import Clarify, Plan, PlannerReply, PlanResult, PlanStep, ReplyStep
from covillm.planning.planner import (
    AutoPlanner,
    Planner,
    PlanningError,
    PlanOutcome,
    RulesPlanner,
    make_planner,
)
from covillm.planning.validate import Finding, ValidationResult, parse_reply, validate

__all__ = [
    "AutoPlanner",
    "Clarify",
    "Finding",
    "Plan",
    "PlanOutcome",
    "PlanResult",
    "PlanStep",
    "Planner",
    "PlannerReply",
    "PlanningError",
    "ReplyStep",
    "RulesPlanner",
    "ValidationResult",
    "make_planner",
    "parse_reply",
    "validate",
]
