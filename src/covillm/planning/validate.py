"""The guard every plan passes: a planner's reply is checked against the scene, the catalog and the
operator's words before anything moves.

Rules (each broken rule is one :class:`Finding` with a stable ``code``):

- ``schema``: the reply parses as :class:`~covillm.planning.plan.PlannerReply`;
- ``empty_question``: a clarify reply carries a non-empty question;
- ``no_steps``: an ok reply has at least one step;
- ``unknown_detection`` / ``duplicate_detection``: every id exists and is used once;
- ``unknown_component`` / ``no_slot`` / ``duplicate_component``: every component is a canonical
  catalog name with a slot on the board, and appears once;
- ``missing_component`` / ``not_instructed``: the steps are exactly the instructed components;
- ``wrong_order``: the steps follow the instructed order when the words give one;

  where the grounder did not understand some words (:attr:`Cues.unsure`), its instructed list
  may be short, so the steps must hold every part it found, in its order, but may add parts
  (the validated :class:`Plan` then carries ``review``: which words the planner mapped to which
  part, shown to the operator for approval);
- ``cue_mismatch``: the reply's associations agree with every cue the grounder resolved;
- ``unsupported_place`` / ``trace_mismatch``: when the reply lists its ``parts`` (association
  and evidence), every ``where`` is a phrase the localization list gives that detection (or
  ``"id N"``), and the steps use exactly those associations;
- ``misquote``: a ``said`` in the trace (a part's clause, a step's name) is the operator's own
  words (case and spacing aside), and no two parts quote the same words;
- ``misnamed``: the component next to a ``said`` is one the quoted words can name
  (:func:`covillm.grounding.naming.may_name`: a step quoted as "round peg" is a circular pin);
- ``misplaced``: a part's ``where`` says what its quote says
  (:func:`covillm.grounding.placing.may_place`: "the second from the top" is not ``top-most``);
- ``request_blocked``: the words themselves are impossible (unknown part, contradiction, ambiguity,
  a cue pointing at nothing, no instruction): only a clarify reply is acceptable.

The whole plan passes or nothing runs: :attr:`ValidationResult.plan` is set only with no findings.
Messages speak to the planner in the second person so they can be fed back to an LLM on retry.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from pydantic import ValidationError

from covillm.catalog import Catalog
from covillm.grounding.cues import Cues
from covillm.grounding.naming import may_name
from covillm.grounding.placing import may_place
from covillm.grounding.spatial import points_of, singled_out
from covillm.grounding.vocabulary import plain
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import Clarify, Plan, PlannerReply, PlanStep


@dataclass(frozen=True)
class Finding:
    code: str
    message: str


@dataclass(frozen=True)
class ValidationResult:
    findings: list[Finding] = field(default_factory=list)
    plan: Plan | None = None
    clarify: Clarify | None = None
    reply: PlannerReply | None = None

    @property
    def ok(self) -> bool:
        """No findings (the reply is an executable plan or a proper question)."""
        return not self.findings

    def feedback(self) -> str:
        """All findings as one text, for an LLM retry."""
        return "\n".join(f"- [{f.code}] {f.message}" for f in self.findings)


def parse_reply(reply: PlannerReply | Mapping[str, Any] | str) -> PlannerReply:
    """A reply object from a model, a dict or JSON text; raises ``ValueError`` with one line."""
    if isinstance(reply, PlannerReply):
        return reply
    data: Any = reply
    if isinstance(reply, str | bytes):
        try:
            data = json.loads(reply)
        except json.JSONDecodeError as exc:
            raise ValueError(f"your reply is not valid JSON ({exc.msg} at char {exc.pos})") from exc
        except RecursionError:
            raise ValueError("your reply nests arrays or objects too deeply to read") from None
    try:
        return PlannerReply.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "reply"
        raise ValueError(
            f"your reply does not match the schema: {where}: {first['msg']}; answer "
            '{"status": "ok"|"clarify", "steps": [{"component": ..., "detection_id": ...}], '
            '"question": ...}'
        ) from exc


def _name(component: str) -> str:
    """A reply's component as the catalog spells names: lower case, single spaces."""
    return " ".join(component.lower().split())


def _texts(texts: str | Sequence[str]) -> list[str]:
    return [texts] if isinstance(texts, str) else list(texts)


def validate(
    reply: PlannerReply | Mapping[str, Any] | str,
    detections: DetectionsFile,
    texts: str | Sequence[str],
    catalog: Catalog,
    cues: Cues | None = None,
) -> ValidationResult:
    """Check ``reply`` against the scene, the catalog and the words (``cues`` from the grounder;
    computed from ``texts`` when not given)."""
    try:
        parsed = parse_reply(reply)
    except ValueError as exc:
        return ValidationResult([Finding("schema", str(exc))])
    if cues is None:
        from covillm.grounding.grounder import ground

        cues = ground(detections, _texts(texts), catalog).cues

    if parsed.status == "clarify":
        if not parsed.question.strip():
            return ValidationResult(
                [Finding("empty_question", "you chose to ask back but your question is empty; "
                         "ask the operator something specific")],
                reply=parsed,
            )
        return ValidationResult(reply=parsed, clarify=Clarify(question=parsed.question.strip()))

    findings: list[Finding] = []
    for issue in cues.blocking:
        findings.append(Finding(
            "request_blocked",
            f"the request cannot be executed as said, so answer with status 'clarify' and ask: "
            f"{issue.message}",
        ))
    if not parsed.steps:
        findings.append(Finding("no_steps", "status 'ok' needs at least one step; list every "
                                "instructed component with its detection id, or ask back"))

    known_ids = {d.id for d in detections.detections}
    canonical = set(catalog.names())
    seen_ids: dict[int, str] = {}
    seen_components: list[str] = []
    cue_of_detection = {d: c for c, d in cues.assignments.items()}
    for step in parsed.steps:
        name = _name(step.component)
        if step.detection_id not in known_ids:
            findings.append(Finding(
                "unknown_detection",
                f"detection {step.detection_id} does not exist; the detections are "
                f"{sorted(known_ids)}",
            ))
        elif step.detection_id in seen_ids:
            findings.append(Finding(
                "duplicate_detection",
                f"detection {step.detection_id} is used for both {seen_ids[step.detection_id]!r} "
                f"and {step.component!r}; each detection is one part",
            ))
        else:
            seen_ids[step.detection_id] = step.component
        if name not in canonical:
            hint = ""
            with contextlib.suppress(KeyError):
                hint = f" (did you mean {catalog.get(name).name!r}?)"
            findings.append(Finding(
                "unknown_component",
                f"{step.component!r} is not a catalog name{hint}; use exactly one of "
                f"{', '.join(catalog.names())}, or ask back if the operator named another part",
            ))
            continue
        try:
            catalog.slot_of(name)
        except (KeyError, StopIteration):
            findings.append(Finding("no_slot", f"{name!r} has no slot on the board"))
        if name in seen_components:
            findings.append(Finding(
                "duplicate_component", f"{name!r} appears in more than one step; list it once"
            ))
            continue
        seen_components.append(name)
        expected = cues.assignments.get(name)
        if expected is not None and expected != step.detection_id:
            findings.append(Finding(
                "cue_mismatch",
                f"the operator's words place the {name} at detection {expected}, "
                f"not {step.detection_id}",
            ))
        said = cue_of_detection.get(step.detection_id)
        if said is not None and said != name:
            findings.append(Finding(
                "cue_mismatch",
                f"the operator's words say detection {step.detection_id} is the {said}, "
                f"not the {name}",
            ))

    if cues.instructed:
        missing = [c for c in cues.instructed if c not in seen_components]
        extra = [c for c in seen_components if c not in cues.instructed]
        if missing:
            findings.append(Finding(
                "missing_component",
                f"the operator asked for {', '.join(missing)} but your steps leave "
                f"{'it' if len(missing) == 1 else 'them'} out",
            ))
        partial = bool(cues.unsure)
        if extra and not cues.all_parts and not partial:
            findings.append(Finding(
                "not_instructed",
                f"the operator did not ask to assemble {', '.join(extra)}; plan only "
                f"{', '.join(cues.instructed)}",
            ))
        kept = [c for c in seen_components if c in cues.instructed] if partial else \
            seen_components
        if cues.ordered and not missing and (partial or not extra) and \
                kept != list(cues.instructed):
            findings.append(Finding(
                "wrong_order",
                f"the instructed order is {' → '.join(cues.instructed)}, your steps give "
                f"{' → '.join(seen_components)}",
            ))
    wanted = set(known_ids) - set(cues.left_out)
    if cues.all_parts and set(seen_ids) != wanted:
        findings.append(Finding(
            "missing_component",
            f"the operator asked to assemble every part: use all {len(known_ids)} detections"
            if not cues.left_out else
            f"the operator asked to assemble every part but {sorted(cues.left_out)}: use "
            f"detections {sorted(wanted)}",
        ))

    findings += trace_findings(parsed, detections)
    findings += quote_findings(parsed, _texts(texts), catalog)
    if findings:
        return ValidationResult(findings, reply=parsed)
    steps = []
    for i, step in enumerate(parsed.steps, start=1):
        name = _name(step.component)
        det = detections.by_id(step.detection_id)
        steps.append(PlanStep(
            step=i, component=name, detection_id=step.detection_id,
            target=catalog.slot_of(name).name, pick_base_m=det.base_m,
        ))
    review = explain(parsed) if cues.unsure else []
    return ValidationResult(reply=parsed, plan=Plan(steps=steps, review=review))


def explain(reply: PlannerReply) -> list[str]:
    """Which of the operator's words the reply mapped to which part, one line each."""
    lines = [f"'{p.said or p.where}' → the {_name(p.component)} (part {p.detection_id}, "
             f"{p.where})" for p in reply.parts]
    for i, s in enumerate(reply.steps, start=1):
        said = f"'{s.said}' → " if s.said else ""
        lines.append(f"step {i}: {said}the {_name(s.component)} (part {s.detection_id})")
    return lines


def trace_findings(reply: PlannerReply, detections: DetectionsFile) -> list[Finding]:
    """Hold an ok reply's steps to its own ``parts``, and each part to the localization list."""
    if not reply.parts:
        return []
    found: list[Finding] = []
    places = singled_out(points_of(detections))
    bound: dict[str, int] = {}
    for part in reply.parts:
        name = _name(part.component)
        ok = part.where == f"id {part.detection_id}" or part.where in places.get(
            part.detection_id, ())
        if not ok:
            where = [i for i, ps in places.items() if part.where in ps]
            at = f"; that is detection {where[0]}" if where else ""
            found.append(Finding(
                "unsupported_place",
                f"{part.where!r} does not single out detection {part.detection_id}{at}",
            ))
        bound[name] = part.detection_id
    for step in reply.steps:
        name = _name(step.component)
        if bound.get(name) != step.detection_id:
            said = "is not among your parts" if name not in bound else \
                f"is detection {bound[name]} in your parts"
            found.append(Finding(
                "trace_mismatch",
                f"step {step.component!r} at detection {step.detection_id}: the {name} {said}",
            ))
    if len(bound) != len(reply.steps):
        found.append(Finding(
            "trace_mismatch", "your parts and your steps must list the same components"
        ))
    return found


def quote_findings(reply: PlannerReply, texts: Sequence[str], catalog: Catalog) -> list[Finding]:
    """Hold every ``said`` of the trace to the operator's words: a quote is copied, not made up,
    and the component beside it is one the quoted words name."""
    words = [plain(t) for t in texts]
    found: list[Finding] = []
    seen: set[str] = set()
    said = [("part", p.said, p.component) for p in reply.parts] + \
        [("step", s.said, s.component) for s in reply.steps]
    for kind, quote, component in said:
        q = plain(quote)
        if not q:
            continue
        if not any(q in w for w in words):
            found.append(Finding(
                "misquote", f"your {kind} says the operator said {quote!r}, but those words are "
                "not in the operator's message; quote the operator exactly"))
        elif kind == "part":
            if q in seen:
                found.append(Finding(
                    "misquote", f"two of your parts quote {quote!r}; quote each part's own words"))
            seen.add(q)
        name = _name(component)
        if not may_name(quote, name, catalog):
            found.append(Finding(
                "misnamed", f"your {kind} quotes {quote!r} for the {name}, but those words do "
                "not name it; give each quote the component it names"))
    bound = {p.detection_id: _name(p.component) for p in reply.parts}
    for part in reply.parts:
        if part.said.strip() and not may_place(part.said, part.where, catalog, bound,
                                               "\n".join(texts)):
            found.append(Finding(
                "misplaced", f"your part quotes {part.said!r} but places it by {part.where!r}, "
                "which is not what those words say; give the place they name"))
    return found
