"""The LLM planner's prompt and reply schema (pure functions; the fine-tuning dataset reuses them).

A request is two chat messages:

- **system**: operational rules, safety constraints and task knowledge - the reply format, the
  nine catalog parts with their sizes and slots, the synonyms operators use;
- **user**: the localization list, one line per detection with precomputed spatial facts (pixel,
  size rank, footprint and height above the table, and the
  location phrases that single it out), then what the operator said.

The text is kept short on purpose: a small local model pays for every prompt token (the system
part is the same for every request, so llama.cpp's prefix cache evaluates it once per process).

The model answers only :class:`~covillm.planning.plan.PlannerReply` JSON: which detection is which
component, in assembly order. It never gives coordinates; pick positions come from the
localization afterwards. Footprint and height are measurements, not guesses: for a detection at
depth ``z`` with a ``w × h`` pixel box, the footprint is ``(w·z/fx) × (h·z/fy)`` and the height of
its top above the table is ``d_s − z`` (``d_s`` the surface depth of the frame).
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from typing import Any

from covillm.catalog import Catalog, Part
from covillm.grounding.cues import Cues
from covillm.grounding.spatial import DetectionFacts, facts, ordinal, points_of, singled_out
from covillm.perception.detections import Detection, DetectionsFile, suggestion_text

RULES = """\
You plan a robot that assembles parts into a task board. A camera localized the parts; the
operator says which part is which and what to assemble. Decide which detection is which
catalog part, in assembly order.
Rules:
1. Reply with JSON only: {"status": "ok", "steps": [{"component": name, "detection_id": id}],
   "question": ""}. Steps in the order the operator wants them.
2. Use only ids from the localization list, each id at most once, each component at most once,
   and only the parts the operator asked for.
3. Never invent parts, ids or positions. Never give coordinates; the robot takes them from the
   localization.
4. Use the spatial facts: each line ends with the places that single that part out
   ("leftmost", "2nd from right", "top-left corner", "above #3" = just above part 3, ...);
   big/small = size rank and footprint; gears are 20 mm tall, pins 50 mm.
5. Safety: if a part is not in the catalog, a description fits no detection or several, the words
   contradict each other, or you are unsure, do not guess: reply {"status": "clarify",
   "steps": [], "question": one specific question}.
"""
SYNONYMS = ("cog = gear, peg = pin, round = circular, square or rectangle = rectangular, "
            "large = big, little or tiny = small, middle = medium")


def _mm(metres: float | None) -> str:
    return f"{(metres or 0.0) * 1000:g}"


def _part_line(part: Part, catalog: Catalog) -> str:
    if part.category == "gear":
        size = f"{part.teeth} teeth, diameter {_mm(part.outer_diameter)} mm"
    elif part.category == "circular pin":
        size = f"diameter {_mm(part.diameter)} mm"
    else:
        w, h = part.section or (0.0, 0.0)
        size = f"section {_mm(w)} x {_mm(h)} mm"
    return f"- {part.name}: {size}; slot {catalog.slot_of(part).name}"


def system_prompt(catalog: Catalog) -> str:
    """Rules, safety constraints, catalog and board knowledge."""
    w, h, _ = catalog.board.size
    parts = "\n".join(_part_line(p, catalog) for p in catalog.parts)
    return (
        f"{RULES}"
        f"Catalog (the only valid component names; gears lie flat and are 20 mm tall, pins stand "
        f"upright and are 50 mm long; each part has one slot on the {_mm(w)} x {_mm(h)} mm "
        f"board: gears on shafts, pins in holes of their shape):\n{parts}\n"
        f"Synonyms: {SYNONYMS}.\n"
    )


def detection_line(det: Detection, fact: DetectionFacts, detections: DetectionsFile,
                   where: Sequence[str] = ()) -> str:
    """One localization line: id, pixel, size rank, footprint, height, and where it lies.

    Raw ranks from the left and from the top are left out: with two parts level within the
    grounder's tolerance they would name an order the operator cannot see; ``where`` carries
    only the ranks that are clear.
    """
    k = detections.frame.intrinsics
    z = det.depth_m
    w_mm = det.bbox_px[0] * z / k.fx * 1000
    h_mm = det.bbox_px[1] * z / k.fy * 1000
    top_mm = (detections.frame.surface_depth_m - z) * 1000
    line = (
        f"- id {det.id}: pixel ({det.pixel[0]:.0f}, {det.pixel[1]:.0f}), "
        f"{ordinal(fact.size_rank)} largest, {w_mm:.0f} x {h_mm:.0f} mm, {top_mm:.0f} mm tall"
    )
    if det.suggestion is not None:  # the memory of components: a guess, not a classification
        line += f", looks like the {suggestion_text(det)} (memory, unconfirmed)"
    return f"{line}; {', '.join(where)}" if where else line


def localization_text(detections: DetectionsFile) -> str:
    """The localization list with precomputed spatial facts, one line per detection.

    Each line ends with the location phrases that single out that detection
    (:func:`covillm.grounding.spatial.singled_out`: "leftmost", "2nd from right", "above #3",
    ...), so that matching the operator's words to a detection is a look-up, not geometry.
    """
    by_id = {f.id: f for f in facts(detections)}
    where = singled_out(points_of(detections))
    ids = ", ".join(str(d.id) for d in detections.detections)
    lines = [f"Localization ({len(detections.detections)} parts; valid ids: {ids}):"]
    lines += [detection_line(d, by_id[d.id], detections, where.get(d.id, ()))
              for d in detections.detections]
    return "\n".join(lines)


def operator_text(messages: Sequence[str]) -> str:
    """What the operator said; with several messages, later ones override earlier ones."""
    msgs = [m.strip() for m in ([messages] if isinstance(messages, str) else messages)]
    msgs = [m for m in msgs if m]
    if len(msgs) == 1:
        return f"Operator: {msgs[0]}"
    head = "Operator (several messages; a later message overrides an earlier one):"
    return "\n".join([head] + [f"{i}. {m}" for i, m in enumerate(msgs, start=1)])


_BETWEEN = "\n\n"  # between the localization list and the operator's words


READING_HEAD = "What the rules parser read for sure (keep it; decide the rest yourself):"


def reading_text(cues: Cues) -> str:
    """The rules parser's confident reading of the words (:class:`~covillm.grounding.cues.Cues`),
    as facts for the model: which id is which part, what to assemble and in which order (only
    when it read everything), the questions it would ask and the words it did not understand.
    Empty when it read nothing."""
    lines = [f"- id {det} is the {comp}"
             for comp, det in sorted(cues.assignments.items(), key=lambda x: x[1])]
    if cues.instructed and not cues.issues:
        what = "in this order" if cues.ordered else "in any order"
        lines.append(f"- assemble {what}: {', '.join(cues.instructed)}")
    lines += [f"- it would ask: {i.message}" for i in cues.blocking]
    lines += [f"- not understood: {i.message}" for i in cues.unsure]
    return "\n".join([READING_HEAD, *lines]) if lines else ""


def build_messages(
    detections: DetectionsFile, messages: Sequence[str], catalog: Catalog,
    cues: Cues | None = None,
) -> list[dict[str, str]]:
    """The chat request: ``[system, user]`` (a fine-tuning example appends the assistant reply).

    With ``cues``, the user message ends with the rules parser's confident reading
    (:func:`reading_text`)."""
    user = localization_text(detections) + _BETWEEN + operator_text(messages)
    reading = reading_text(cues) if cues is not None else ""
    if reading:
        user += _BETWEEN + reading
    return [
        {"role": "system", "content": system_prompt(catalog)},
        {"role": "user", "content": user},
    ]


def reply_schema(allowed_ids: Sequence[int], catalog: Catalog) -> dict[str, Any]:
    """The strict JSON schema of :class:`~covillm.planning.plan.PlannerReply` for one scene.

    ``detection_id`` is an enum of the detected ids and ``component`` an enum of the catalog's
    canonical names; every property is required and no others are allowed (OpenAI ``strict``);
    ``steps`` holds at most one step per detection. With no detections there is nothing to plan:
    only ``clarify`` with no steps is allowed.
    """
    ids = sorted({int(i) for i in allowed_ids})
    step: dict[str, Any] = {
        "type": "object",
        "properties": {
            "component": {"type": "string", "enum": catalog.names()},
            "detection_id": {"type": "integer", "enum": ids} if ids else {"type": "integer"},
        },
        "required": ["component", "detection_id"],
        "additionalProperties": False,
    }
    # never more steps than detections (each id once); this also ends a looping small model
    steps: dict[str, Any] = {"type": "array", "items": step, "maxItems": len(ids)}
    return {
        "type": "object",
        "properties": {
            "status": {"type": "string", "enum": ["ok", "clarify"] if ids else ["clarify"]},
            "steps": steps,
            "question": {"type": "string"},
        },
        "required": ["status", "steps", "question"],
        "additionalProperties": False,
    }


def places_in(user: str) -> dict[int, list[str]]:
    """Per detection id, the places a reply's ``parts[].where`` may name, read back from a
    localization list as :func:`localization_text` writes it: ``"id N"`` and every location
    phrase of that line."""
    out: dict[int, list[str]] = {}
    for line in user.splitlines():
        m = _LINE.match(line)
        if m:
            i = int(m.group(1))
            phrases = m.group(2).split(", ") if m.group(2) else []
            out[i] = [f"id {i}", *phrases]
    return out


def words_in(user: str) -> str:
    """The operator's words in a request as :func:`build_messages` writes it (what follows the
    localization list), which a reply's ``said`` quotes."""
    head, sep, rest = user.partition(_BETWEEN)
    words = rest if sep else head
    return words.split(_BETWEEN + READING_HEAD)[0]


_LINE = re.compile(r"- id (\d+): pixel \([^)]*\), [^;]*?mm tall(?:; (.*))?$")


def reply_text(steps: Sequence[tuple[str, int]] = (), question: str = "",
               parts: Sequence[tuple[str, str, int]] = (), said: Sequence[str] = (),
               quotes: Sequence[str] = ()) -> str:
    """A reply as the model should write it (for fine-tuning targets and tests); ``parts`` are
    ``(component, where, detection_id)`` associations written before the steps (``quotes``: the
    operator's words about each), ``said`` the instruction's name for each step."""
    body: dict[str, Any] = {}
    if parts:
        qs = list(quotes) if quotes else [None] * len(parts)
        body["parts"] = [({"said": q} if q is not None else {})
                         | {"component": c, "where": w, "detection_id": d}
                         for q, (c, w, d) in zip(qs, parts, strict=True)]
    names = list(said) if said else [None] * len(steps)
    body |= {
        "status": "clarify" if question else "ok",
        "steps": [({"said": n} if n is not None else {}) | {"component": c, "detection_id": d}
                  for n, (c, d) in zip(names, steps, strict=True)],
        "question": question,
    }
    return json.dumps(body)
