"""The name-mismatch episode set (data/orchestrator/name_mismatch.jsonl): Re-Plan's test.

Shipped valid_seen trajectories whose goal receptacle is a Desk (or an ArmChair, or a SideTable)
in a floor plan that has no object of the type the instruction names instead ("table" → the planner
plans DiningTable; "sofa" → Sofa; "desk" → Desk). The goal stays the trajectory's own, so only an agent
that notices the named thing is missing and substitutes what is there can succeed. Build with
`python -m robogpt_cli.builders.mismatch` (reads only the project's data/alfred_traj).
"""

from __future__ import annotations

import json
import re

from robogpt_shared.alfred import load_split
from robogpt_shared.ontology import load_ontology
from robogpt_shared.paths import data_dir

OUT = data_dir() / "orchestrator" / "name_mismatch.jsonl"
# receptacle in the room -> (word the instruction uses, types that must be absent from the floor plan)
SWAPS = {
    "Desk": ("table", {"DiningTable", "SideTable", "CoffeeTable"}),
    "SideTable": ("desk", {"Desk"}),
    "ArmChair": ("sofa", {"Sofa"}),
    "Sofa": ("armchair", {"ArmChair"}),
    "DiningTable": ("desk", {"Desk"}),
}
TASKS = {"pick_and_place_simple", "pick_two_obj_and_place"}


def words(object_type: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", " ", object_type).lower()


def build() -> list[dict]:
    onto = load_ontology()
    rows = []
    trajs = {**load_split("valid_seen"), **load_split("train_sample500")}
    for tid, traj in sorted(trajs.items()):
        if traj["task_type"] not in TASKS:
            continue
        p = traj["pddl_params"]
        parent, obj = p["parent_target"], p["object_target"]
        if parent not in SWAPS or not obj or p["object_sliced"]:  # slicing is not in the instruction
            continue
        word, absent = SWAPS[parent]
        scene_types = set(onto.scene_object_types.get(str(traj["scene"]["scene_num"]), []))
        if scene_types & absent:
            continue
        two = traj["task_type"] == "pick_two_obj_and_place"
        thing = f"two {words(obj)}s" if two else f"the {words(obj)}"
        rows.append({"id": f"mismatch/{tid}", "trajectory": tid, "instruction": f"Put {thing} on the {word}.",
                     "room_has": parent, "instruction_names": word})
    return rows


if __name__ == "__main__":
    rows = build()
    OUT.write_text("".join(json.dumps(r) + "\n" for r in rows))
    print(f"wrote {OUT}: {len(rows)} episodes")
