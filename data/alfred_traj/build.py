"""Rebuild the shipped trajectories and the simulator's scene catalogue from the raw ALFRED release.

Run from the repository root, with the raw tar unpacked OUTSIDE the repository:

    mkdir -p /tmp/alfred && zstd -dc ../shared/alfred/raw/alfred_json_2.1.0_train_valid_seen.tar.zst | tar x -C /tmp/alfred
    .venv/bin/python data/alfred_traj/build.py /tmp/alfred/json_2.1.0

Writes
- data/alfred_traj/valid_seen.jsonl.zst   all 251 valid_seen trajectories, trimmed
- data/alfred_traj/train_sample500.jsonl.zst   500 train trajectories, `random.Random(20260213).sample` of the
  sorted train paths, trimmed
- data/alfred_traj/unseen_dev.jsonl.zst, unseen_test.jsonl.zst   every train trajectory of the held-out floor
  plans (robogpt_simulator.scene.HELD_OUT_FLOOR_PLANS: 5 / 210 / 305 / 420 and 30 / 220 / 310 / 430), trimmed,
  with ids `unseen_dev/<task_folder>/<trial>`
- services/simulator/robogpt_simulator/data/scene_catalog.json   mined from the train trajectories that are
  NOT shipped and NOT on a held-out floor plan (valid_seen, the 500-sample and the unseen splits stay held
  out, so the replay figures are not fitted to them): per floor plan, the fixed objects that the layouts' openable.json does not list but the expert actions name
  (Faucet, DeskLamp, FloorLamp, extra GarbageCan/CoffeeMachine/Drawer ...), the grid cells the expert stands
  on that layout.npy misses (it was computed with the default object placement), and the number of pieces
  each sliceable type breaks into (max slice index seen + 1).
"""

from __future__ import annotations

import json
import random
import sys
from collections import defaultdict
from pathlib import Path

import zstandard
from robogpt_simulator.scene import HELD_OUT, HELD_OUT_FLOOR_PLANS, named_statics, walked_cells

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "data" / "alfred_traj"
CATALOG = ROOT / "services" / "simulator" / "robogpt_simulator" / "data" / "scene_catalog.json"
LAYOUTS = ROOT / "services" / "simulator" / "robogpt_simulator" / "data" / "layouts"
SEED = 20260213
SAMPLE = 500


def trim(traj: dict, traj_id: str) -> dict:
    """Keep what the simulator needs: scene, task parameters, expert actions (no masks), goal texts."""
    scene = traj["scene"]
    return {
        "id": traj_id,
        "task_id": traj["task_id"],
        "task_type": traj["task_type"],
        "pddl_params": traj["pddl_params"],
        "scene": {k: scene[k] for k in ("floor_plan", "scene_num", "init_action", "object_poses",
                                        "object_toggles", "dirty_and_empty", "random_seed") if k in scene},
        "plan": {
            "low_actions": [{"api_action": a["api_action"], "high_idx": a["high_idx"]}
                            for a in traj["plan"]["low_actions"]],
            "high_pddl": [{"high_idx": h["high_idx"], "discrete_action": h["discrete_action"]}
                          for h in traj["plan"]["high_pddl"]],
        },
        "turk_annotations": {"anns": [{"task_desc": a["task_desc"], "high_descs": a.get("high_descs", [])}
                                      for a in traj["turk_annotations"]["anns"]]},
    }


def write_jsonl_zst(path: Path, rows: list[dict]) -> None:
    raw = "".join(json.dumps(r, separators=(",", ":")) + "\n" for r in rows).encode()
    path.write_bytes(zstandard.ZstdCompressor(level=19).compress(raw))
    print(f"{path}: {len(rows)} rows, {path.stat().st_size / 1e6:.2f} MB")


def build_catalog(paths: list[Path]) -> dict:
    """What the expert actions of `paths` name beyond the layouts, per floor plan; the same rules
    (scene.named_statics, scene.walked_cells) as a task's own file completes its world with."""
    statics: dict[str, dict[str, str]] = defaultdict(dict)
    cells: dict[str, set[tuple[int, int]]] = defaultdict(set)
    slices: dict[str, int] = {}
    for path in paths:
        traj = json.loads(path.read_text())
        plan = traj["scene"]["floor_plan"]
        assert plan not in HELD_OUT, plan
        low = traj["plan"]["low_actions"]
        init = traj["scene"]["init_action"]
        openable = json.loads((LAYOUTS / f"{plan}-openable.json").read_text())
        movables = [(p["objectName"].split("_")[0], (p["position"]["x"], p["position"]["y"], p["position"]["z"]))
                    for p in traj["scene"]["object_poses"]]
        cells[plan] |= walked_cells(init["x"], init["z"], init["rotation"], low)
        statics[plan] |= named_statics(low, set(openable), movables)
        for act in low:
            for key in ("objectId", "receptacleObjectId"):
                piece = (act["api_action"].get(key) or "").split("|")[-1]
                if "Sliced_" in piece:  # Type|x|y|z|TypeSliced_i
                    kind, idx = piece.rsplit("_", 1)
                    slices[kind] = max(slices.get(kind, 0), int(idx) + 1)
    return {
        "source": "mined from the objectIds of ALFRED's expert low_actions (askforalfred/alfred json_2.1.0, MIT)",
        "floor_plans": sorted(cells, key=lambda n: int(n[9:])),
        "trajectories": len(paths),
        "slice_counts": dict(sorted(slices.items())),
        "statics": {k: dict(sorted(v.items())) for k, v in sorted(statics.items())},
        "extra_cells": {k: sorted(v - _layout_cells(k)) for k, v in sorted(cells.items())},
    }


def _layout_cells(plan: str) -> set[tuple[int, int]]:
    import numpy as np

    grid = np.load(LAYOUTS / f"{plan}-layout.npy")
    return {(round(x / 0.25), round(z / 0.25)) for x, z in grid.tolist()}


def main(src: str) -> None:
    base = Path(src)
    valid = sorted(base.glob("valid_seen/*/*/traj_data.json"))
    train = sorted(base.glob("train/*/*/traj_data.json"))
    assert len(valid) == 251 and len(train) == 6574, (len(valid), len(train))
    sample = sorted(random.Random(SEED).sample(train, SAMPLE))

    def rows(paths: list[Path], split: str | None = None) -> list[dict]:
        def name(p: Path) -> str:
            rel = p.parent.relative_to(base)
            return str(rel) if split is None else f"{split}/{rel.relative_to(rel.parts[0])}"
        return [trim(json.loads(p.read_text()), name(p)) for p in paths]

    def floor_plan(path: Path) -> str:
        return "FloorPlan" + path.parent.parent.name.rsplit("-", 1)[1]

    write_jsonl_zst(OUT / "valid_seen.jsonl.zst", rows(valid))
    write_jsonl_zst(OUT / "train_sample500.jsonl.zst", rows(sample))
    for split, plans in HELD_OUT_FLOOR_PLANS.items():
        write_jsonl_zst(OUT / f"{split}.jsonl.zst", rows([p for p in train if floor_plan(p) in plans], split))
    shipped = set(sample)
    catalog = build_catalog([p for p in train if p not in shipped and floor_plan(p) not in HELD_OUT])
    CATALOG.write_text(json.dumps(catalog, indent=1))
    print(f"{CATALOG}: {sum(len(v) for v in catalog['statics'].values())} statics, "
          f"{sum(len(v) for v in catalog['extra_cells'].values())} extra cells, slices {catalog['slice_counts']}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/tmp/alfred/json_2.1.0")
