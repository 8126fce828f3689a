"""Leave one phrase family out: an adapter trained without family ``F``, scored on ``F`` only.

For each family ``F`` of :data:`covillm.synth.families.FAMILIES` the adapter is
``<root>/<F>``: taken as it is when it exists (trained elsewhere, e.g. by the README's recipe run
on ``covillm dataset --exclude-family F``), else trained here on
:func:`~covillm.finetune.dataset.build_dataset` with ``families = FAMILIES \\ {F}`` (the same
seeds for every ``F``) and, for the llama.cpp planner, exported to GGUF. The score of the
held-out family is then the planner with that adapter on requests of ``F`` alone
(:func:`held_out_cases`, seeds from :data:`~covillm.finetune.dataset.TEST_SEED_BASE`, never
trained on), so it measures words of a style the model never saw.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path

from covillm.catalog import Catalog, load_catalog
from covillm.finetune import FinetuneError
from covillm.finetune.dataset import TEST_SEED_BASE, build_dataset, write_jsonl
from covillm.synth.families import FAMILIES, family_names
from covillm.synth.phrasing import Request
from covillm.synth.scenes import Scene, random_scene

LOFO_SEED = 500_000  # training seeds of every held-out run (below the test range)


@dataclass(frozen=True)
class HeldOutRun:
    """How many examples and steps one held-out adapter is trained with (``steps`` 360 and
    ``examples`` 400 are the README's recipe; a test uses 2 steps)."""

    examples: int = 400
    steps: int = 360
    rank: int = 16
    threads: int = 2
    precision: str = "auto"


def adapter_for(family: str, root: Path, run: HeldOutRun, gguf: bool,
                catalog: Catalog | None = None) -> tuple[Path, bool]:
    """``(adapter directory for family held out, whether it was trained now)``."""
    if family not in FAMILIES:
        raise FinetuneError(f"unknown phrase family {family!r}; known: {', '.join(FAMILIES)}")
    out = root / family
    if (out / "adapter_config.json").is_file():
        trained = False
    else:
        from covillm.finetune import lora

        train = build_dataset(run.examples, LOFO_SEED, catalog,
                              families=family_names(exclude=[family]))
        assert all(e.family != family for e in train)
        write_jsonl(root / f"train-without-{family}.jsonl", train)
        rows = [e.to_json() for e in train]
        cfg = lora.TrainConfig(steps=run.steps, rank=run.rank, alpha=2 * run.rank,
                               threads=run.threads, precision=run.precision)
        lora.train(rows, out, cfg)
        trained = True
    if gguf:
        from covillm.finetune.gguf_export import export_adapter
        from covillm.planning.llm.gguf_ft import adapter_gguf

        if not adapter_gguf(out).is_file():
            export_adapter(out)
    return out, trained


def held_out_cases(family: str, n: int, catalog: Catalog | None = None
                   ) -> list[tuple[Scene, Request]]:
    """``n`` requests of ``family`` alone, on evaluation scenes (2-4 parts)."""
    catalog = catalog or load_catalog()
    make = FAMILIES[family]
    out: list[tuple[Scene, Request]] = []
    seed = TEST_SEED_BASE
    while len(out) < n and seed < TEST_SEED_BASE + 50 * n:
        rng = random.Random(seed)
        seed += 1
        scene = random_scene(rng, rng.randint(2, 4), catalog)
        req = make(scene, rng)
        if req is not None:
            out.append((scene, req))
    return out
