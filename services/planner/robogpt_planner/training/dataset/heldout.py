"""The planning dataset's held-out templated examples as a `robogpt plan eval` file.

`robogpt train planner` keeps a stable 2 % of the examples out of training
(`training.examples.is_holdout`, by a hash of the id). Their goal-only compound and long
instructions, with their canonical plans, are what `data/planner/heldout_multigoal.jsonl.zst` holds:

    robogpt data build && python -m robogpt_planner.training.dataset.heldout
    robogpt plan eval data/planner/heldout_multigoal.jsonl.zst --backend robo
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from robogpt_shared.contracts.plan import PlanStep

from robogpt_planner.training.examples import is_holdout
from robogpt_planner.training.train import TrainConfig

CATEGORIES = ("compound", "long")


def records(dataset: Path) -> list[dict]:
    share = TrainConfig().holdout
    out = []
    with dataset.open() as lines:
        for line in lines:
            e = json.loads(line)
            if e["category"] in CATEGORIES and not e["steps"] and is_holdout(e["id"], share):
                plan = [PlanStep.parse(s).model_dump(mode="json") for s in e["plan"]]
                out.append({"id": e["id"], "category": e["category"], "instruction": e["instruction"], "plan": plan})
    return out


def main(dataset: str = "data/planning/build/planning.jsonl",
         out: str = "data/planner/heldout_multigoal.jsonl.zst") -> None:
    import zstandard

    rows = records(Path(dataset))
    text = "".join(json.dumps(r) + "\n" for r in rows)
    Path(out).write_bytes(zstandard.ZstdCompressor(level=19).compress(text.encode()))
    print(f"{len(rows)} held-out compound / long examples -> {out}")


if __name__ == "__main__":
    main(*sys.argv[1:])
