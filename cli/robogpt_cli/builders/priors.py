"""Builds data/orchestrator/receptacle_priors.json, the agent's object -> receptacle priors
(robogpt_orchestrator.agent.priors reads it): `python -m robogpt_cli.builders.priors`.

Each ALFRED train trajectory the project ships (train_sample500, less the held-out floor plans) is
placed by the built-in simulator, and every pickupable object's direct parent receptacle is counted.
"""

from __future__ import annotations

import json
from collections import Counter, defaultdict

from robogpt_orchestrator.agent.priors import PRIORS_PATH
from robogpt_shared.alfred import load_split
from robogpt_shared.contracts.simulator import ResetRequest
from robogpt_simulator.main import build_service
from robogpt_simulator.scene import HELD_OUT
from robogpt_simulator.settings import SimulatorSettings


def build(split: str = "train_sample500") -> tuple[dict[str, dict[str, int]], list[str]]:
    """The counts, and the floor plans they were counted on."""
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


if __name__ == "__main__":
    PRIORS_PATH.parent.mkdir(parents=True, exist_ok=True)
    counts, plans = build()
    data = {"source": "ALFRED train (data/alfred_traj/train_sample500.jsonl.zst, less the held-out floor plans) "
                      "object_poses, placed by the built-in simulator; counts of direct parent receptacle per object type",
            "floor_plans": plans, "counts": counts}
    PRIORS_PATH.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    print(f"wrote {PRIORS_PATH} ({len(data['counts'])} object types)")
