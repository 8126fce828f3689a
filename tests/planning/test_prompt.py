"""The planner prompt and the strict reply schema (pure functions)."""

from __future__ import annotations

import json

import pytest
from pydantic import ValidationError

from covillm.catalog import load_catalog
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import PlannerReply
from covillm.planning.prompt import (
    build_messages,
    localization_text,
    operator_text,
    places_in,
    reply_schema,
    reply_text,
    system_prompt,
)

CATALOG = load_catalog()
WORDS = "the small gear is the rightmost part, assemble it"


def scene() -> DetectionsFile:
    """Three parts at 0.4 m: a big flat one on the right, two small tall ones left and centre."""
    k = {"width": 640, "height": 480, "fx": 384.0, "fy": 384.0, "ppx": 320.0, "ppy": 240.0}
    dets = [
        {"id": 1, "pixel": [500, 100], "depth_m": 0.38, "area_px": 2000, "bbox_px": [62, 62]},
        {"id": 2, "pixel": [100, 400], "depth_m": 0.35, "area_px": 60, "bbox_px": [8, 8]},
        {"id": 3, "pixel": [320, 240], "depth_m": 0.35, "area_px": 110, "bbox_px": [12, 8]},
    ]
    return DetectionsFile.model_validate({
        "frame": {"intrinsics": k, "depth_scale": 0.001, "surface_depth_m": 0.40},
        "detections": dets,
    })


def test_system_prompt_holds_rules_catalog_and_board() -> None:
    text = system_prompt(CATALOG)
    for part in CATALOG.parts:
        assert f"- {part.name}: " in text
        assert f"slot {part.slot}" in text
    assert "at most once" in text
    assert "Never invent" in text
    assert '"status": "clarify"' in text
    assert "384 x 384 mm board" in text
    assert "60 teeth, diameter 62 mm" in text  # big gear
    assert "section 16 x 10 mm" in text  # big rectangular pin
    assert "cog = gear" in text


def test_localization_lists_every_detection_with_spatial_facts() -> None:
    text = localization_text(scene())
    lines = text.splitlines()
    assert len(lines) == 4
    assert lines[0] == "Localization (3 parts; valid ids: 1, 2, 3):"
    one, two, three = lines[1:]
    # footprint = bbox · z / f (62 px · 0.38 m / 384 px = 61 mm), height = d_s − z
    assert one == ("- id 1: pixel (500, 100), 1st largest, 61 x 61 mm, 20 mm tall; rightmost, "
                   "top-most, top-right corner, largest, right of #3, above #3, next to #3")
    assert two.startswith("- id 2: pixel (100, 400), 3rd largest, 7 x 7 mm, 50 mm tall; ")
    assert "leftmost" in two and "bottom-most" in two and "smallest" in two
    assert "between #1 and #2" in three  # the centre part
    assert "leftmost" not in one + three and "largest, " not in two.split("; ")[1]


def test_places_read_back_from_the_localization_list() -> None:
    text = localization_text(scene())
    places = places_in(text)
    assert sorted(places) == [1, 2, 3]
    for line, i in zip(text.splitlines()[1:], (1, 2, 3), strict=True):
        phrases = line.split("; ", 1)[1].split(", ") if "; " in line else []
        assert places[i] == [f"id {i}", *phrases]
    assert "rightmost" in places[1]
    assert places_in("Operator: the small gear") == {}


def test_operator_text_keeps_message_order() -> None:
    assert operator_text(["take the gear"]) == "Operator: take the gear"
    text = operator_text(["take the gear", "  ", "no, the left one"])
    assert "later message overrides" in text
    assert text.index("1. take the gear") < text.index("2. no, the left one")


def test_build_messages_is_system_then_user_and_pure() -> None:
    dets = scene()
    before = dets.model_dump()
    msgs = build_messages(dets, [WORDS], CATALOG)
    assert [m["role"] for m in msgs] == ["system", "user"]
    assert msgs[0]["content"] == system_prompt(CATALOG)
    assert msgs[1]["content"].startswith("Localization (3 parts")
    assert msgs[1]["content"].endswith(f"Operator: {WORDS}")
    assert build_messages(dets, [WORDS], CATALOG) == msgs
    assert dets.model_dump() == before


def test_reply_schema_is_strict_with_enums() -> None:
    schema = reply_schema([3, 1, 2, 3], CATALOG)
    assert schema["additionalProperties"] is False
    assert set(schema["required"]) == set(schema["properties"]) == {"status", "steps", "question"}
    step = schema["properties"]["steps"]["items"]
    assert step["additionalProperties"] is False
    assert set(step["required"]) == {"component", "detection_id"}
    assert step["properties"]["detection_id"]["enum"] == [1, 2, 3]
    assert step["properties"]["component"]["enum"] == CATALOG.names()
    assert schema["properties"]["status"]["enum"] == ["ok", "clarify"]
    assert schema["properties"]["steps"]["maxItems"] == 3
    json.dumps(schema)  # plain JSON for the API


def test_reply_schema_without_detections_only_allows_asking() -> None:
    schema = reply_schema([], CATALOG)
    assert schema["properties"]["status"]["enum"] == ["clarify"]
    assert schema["properties"]["steps"]["maxItems"] == 0


def test_reply_schema_matches_planner_reply_model() -> None:
    """The schema's field set is the pydantic model's required set (``parts`` is optional and
    left out of the strict schema), so a schema-valid reply parses."""
    schema = reply_schema([1, 2], CATALOG)
    model = PlannerReply.model_json_schema()
    assert set(schema["properties"]) == set(model["required"])
    assert set(model["properties"]) - set(model["required"]) == {"parts"}
    good = reply_text([("small gear", 2), ("big gear", 1)])
    assert PlannerReply.model_validate_json(good).steps[1].detection_id == 1
    asks = PlannerReply.model_validate_json(reply_text(question="Which one is the gear?"))
    assert asks.status == "clarify" and asks.steps == []
    with pytest.raises(ValidationError):
        PlannerReply.model_validate_json('{"status": "ok", "steps": []}')


def test_the_prompt_carries_the_parsers_confident_reading() -> None:
    from covillm.grounding import ground
    from covillm.planning.prompt import READING_HEAD, reading_text, words_in

    words = "the big gear is the rightmost part, assemble it"
    cues = ground(scene(), [words], CATALOG).cues
    text = reading_text(cues)
    assert text.splitlines() == [READING_HEAD, "- id 1 is the big gear",
                                 "- assemble in any order: big gear"]
    user = build_messages(scene(), [words], CATALOG, cues=cues)[1]["content"]
    assert user.endswith(text)
    assert words_in(user) == f"Operator: {words}"  # quotes are checked against the words only
    assert build_messages(scene(), [words], CATALOG)[1]["content"] == user.split(
        "\n\n" + READING_HEAD)[0]  # without cues: the fine-tuning dataset's prompt


def test_questions_and_words_not_understood_are_named_and_no_order_is_claimed() -> None:
    from covillm.grounding import ground
    from covillm.planning.prompt import reading_text

    words = ("the big gear is the rightmost part, the big circular pin and the small circular "
             "pin are on the left, assemble the big gear")
    lines = reading_text(ground(scene(), [words], CATALOG).cues).splitlines()
    assert "- id 1 is the big gear" in lines
    assert any(x.startswith("- not understood: I did not understand 'the big circular pin")
               for x in lines)
    assert not any(x.startswith("- assemble") for x in lines)
    small = reading_text(ground(scene(), ["the small gear is the rightmost part, assemble it"],
                               CATALOG).cues).splitlines()
    assert any(x.startswith("- it would ask: You said part 1 is the small gear") for x in small)
