"""Object -> receptacle priors: where each pickupable type starts in ALFRED's training scenes.

Built once (`python -m robogpt_cli.builders.priors`) from the ALFRED train trajectories the
project ships (data/alfred_traj/train_sample500.jsonl.zst), less those on the held-out floor plans
(robogpt_simulator.scene.HELD_OUT_FLOOR_PLANS): each trajectory's `object_poses` are placed by the
built-in simulator, and every object's direct parent receptacle is counted. The priors are
type-level (receptacle type given object type), nothing in them names a floor plan. The
counts are shipped in data/orchestrator/receptacle_priors.json; at run time only that file is read.
P(receptacle | object) is the count normalised per object type, with a floor-type fallback.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

from robogpt_shared.paths import data_dir

PRIORS_PATH = data_dir() / "orchestrator" / "receptacle_priors.json"
GENERIC = ("CounterTop", "DiningTable", "Shelf", "SideTable", "Desk", "Dresser", "CoffeeTable", "Cabinet",
           "Drawer", "Fridge", "Sofa", "ArmChair", "Bed", "SinkBasin", "Microwave", "Toilet", "BathtubBasin")


@cache
def load_priors(path: str = str(PRIORS_PATH)) -> dict[str, dict[str, float]]:
    raw = json.loads(Path(path).read_text())["counts"]
    return {t: {r: n / sum(c.values()) for r, n in c.items()} for t, c in raw.items()}


def receptacle_order(object_type: str) -> list[str]:
    """Receptacle types, likeliest first, for where to look for `object_type`."""
    prior = load_priors().get(object_type, {})
    ranked = sorted(prior, key=lambda r: -prior[r])
    return ranked + [r for r in GENERIC if r not in prior]
