"""What the page shows: the plan card's evidence, the depth view, PNG bytes."""

from __future__ import annotations

import cv2
import numpy as np

from covillm.catalog import load_catalog
from covillm.console.views import chosen_by, depth_view, plan_card, png
from covillm.planning.plan import Plan, PlannerReply, PlanStep, ReplyPart, ReplyStep

CATALOG = load_catalog()
PLAN = Plan(steps=[
    PlanStep(step=1, component="small gear", detection_id=2, target="shaft_small",
             pick_base_m=(0.4188, 0.1481, 0.02)),
    PlanStep(step=2, component="medium circular pin", detection_id=1, target="round_12"),
])  # fmt: skip
WORDS = ["The leftmost one is the small gear, the other is a medium round pin. Gear first."]


def test_the_card_quotes_the_clauses_that_name_each_part() -> None:
    card = plan_card(PLAN, None, WORDS, CATALOG)["steps"]
    assert card[0]["pick_mm"] == [418.8, 148.1, 20.0] and card[1]["pick_mm"] is None
    assert [s["detection_id"] for s in card] == [2, 1]
    assert "the small gear" in " ".join(card[0]["words"])
    assert all("round pin" not in w for w in card[0]["words"])
    assert any("medium round pin" in w for w in card[1]["words"])


def test_a_planners_own_quotes_come_first() -> None:
    reply = PlannerReply(
        parts=[ReplyPart(said="the cog on the left", component="small gear", where="id 2",
                         detection_id=2)],
        status="ok",
        steps=[ReplyStep(said="then the pin", component="medium circular pin", detection_id=1)],
        question="",
    )
    card = plan_card(PLAN, reply, WORDS, CATALOG)["steps"]
    assert card[0]["words"] == ["the cog on the left"] and card[1]["words"] == ["then the pin"]


def test_words_that_name_no_part_choose_nothing() -> None:
    assert chosen_by("small gear", ["the leftmost one, then the other"], CATALOG) == []


def test_depth_view_colours_near_red_far_blue_and_no_depth_black() -> None:
    depth = np.full((4, 4), 400, np.uint16)
    depth[0, 0], depth[3, 3] = 300, 0
    img = depth_view(depth, 0.001)
    assert img.shape == (4, 4, 3) and (img[3, 3] == 0).all()
    assert img[0, 0, 2] > img[0, 0, 0] and img[1, 1, 0] > img[1, 1, 2]
    assert (depth_view(np.zeros((2, 2), np.uint16), 0.001) == 0).all()
    back = cv2.imdecode(np.frombuffer(png(img), np.uint8), cv2.IMREAD_COLOR)
    assert (back == img).all()
