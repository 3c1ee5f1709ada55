"""Object -> receptacle priors: where each pickupable type starts in ALFRED's training scenes.

Built once (`python -m robogpt_orchestrator.agent.priors`) from the ALFRED train trajectories the
project ships (data/alfred_traj/train_sample500.jsonl.zst), less those on the held-out floor plans
(robogpt_simulator.scene.HELD_OUT_FLOOR_PLANS): each trajectory's `object_poses` are placed by the
built-in simulator, and every object's direct parent receptacle is counted. The priors are
type-level (receptacle type given object type), nothing in them names a floor plan. The
counts are shipped in data/orchestrator/receptacle_priors.json; at run time only that file is read.
P(receptacle | object) is the count normalised per object type, with a floor-type fallback.
"""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from functools import cache
from pathlib import Path

from robogpt_shared.paths import data_dir

PRIORS_PATH = data_dir() / "orchestrator" / "receptacle_priors.json"
GENERIC = ("CounterTop", "DiningTable", "Shelf", "SideTable", "Desk", "Dresser", "CoffeeTable", "Cabinet",
           "Drawer", "Fridge", "Sofa", "ArmChair", "Bed", "SinkBasin", "Microwave", "Toilet", "BathtubBasin")


def build(split: str = "train_sample500") -> tuple[dict[str, dict[str, int]], list[str]]:
    """The counts, and the floor plans they were counted on."""
    from robogpt_shared.contracts.simulator import ResetRequest
    from robogpt_simulator.dataset import load_split
    from robogpt_simulator.main import build_service
    from robogpt_simulator.scene import HELD_OUT
    from robogpt_simulator.settings import SimulatorSettings

    service = build_service(SimulatorSettings())
    counts: dict[str, Counter] = defaultdict(Counter)
    plans: set[str] = set()
    for traj_id, row in sorted(load_split(split).items()):
        if row["scene"]["floor_plan"] in HELD_OUT:
            continue
        plans.add(row["scene"]["floor_plan"])
        reset = service.reset(ResetRequest(trajectory_id=traj_id, render=False))
        state = service.state(reset.episode_id)
        types = {o.object_id: o.object_type for o in state.objects}
        for o in state.objects:
            if o.pickupable and o.parent_receptacle in types:
                counts[o.object_type][types[o.parent_receptacle]] += 1
        service.close(reset.episode_id)
    return {t: dict(c.most_common()) for t, c in sorted(counts.items())}, sorted(plans, key=lambda n: int(n[9:]))


@cache
def load_priors(path: str = str(PRIORS_PATH)) -> dict[str, dict[str, float]]:
    raw = json.loads(Path(path).read_text())["counts"]
    return {t: {r: n / sum(c.values()) for r, n in c.items()} for t, c in raw.items()}


def receptacle_order(object_type: str) -> list[str]:
    """Receptacle types, likeliest first, for where to look for `object_type`."""
    prior = load_priors().get(object_type, {})
    ranked = sorted(prior, key=lambda r: -prior[r])
    return ranked + [r for r in GENERIC if r not in prior]


if __name__ == "__main__":
    PRIORS_PATH.parent.mkdir(parents=True, exist_ok=True)
    counts, plans = build()
    data = {"source": "ALFRED train (data/alfred_traj/train_sample500.jsonl.zst, less the held-out floor plans) "
                      "object_poses, placed by the built-in simulator; counts of direct parent receptacle per object type",
            "floor_plans": plans, "counts": counts}
    PRIORS_PATH.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    print(f"wrote {PRIORS_PATH} ({len(data['counts'])} object types)")
