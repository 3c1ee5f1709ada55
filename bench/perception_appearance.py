"""The flat-colour `learned` perception net on flat vs textured frames (issue 22).

    .venv/bin/python bench/perception_appearance.py [--worlds-per-plan 3] [--views 2] [--json]

Frames: unseen floor plans (the `unseen_test` split's, FloorPlan30 / 220 / 310 / 430; all multiples
of 5, so the shipped net never trained on them), the first `--worlds-per-plan` trajectories of each
(their initial scenes), `--views` seeded views of each (a random reachable cell, yaw and horizon, as
`robogpt perception eval` draws them), at 300 x 300. Each view is rendered twice, at the same pose:
flat colours (what the net was trained on) and the textured appearance with the evaluation
appearance seed appearance_seed("eval", k) of world k. Ground truth (labels, depth) is the same
for both: the appearance changes RGB only. The figures are perception's own `evaluate` (mIoU over
the classes present, pixel accuracy, depth abs-rel).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import json
import time

import numpy as np
from robogpt_perception.learned.data import frame_set
from robogpt_perception.learned.evaluate import EVAL_SEED, evaluate

from robogpt_cli.builders.perception_frames import HORIZON_P, HORIZONS, class_labels, worlds
from robogpt_simulator.appearance import FLAT, Appearance, appearance_seed
from robogpt_simulator.render import render_frames

SPLIT = "unseen_test"


def frames(worlds_per_plan: int, views: int, seed: int):
    """(flat FrameSet, textured FrameSet, {floor plan: appearance seeds}) at the same poses."""
    rng = np.random.default_rng(seed)
    flat, textured, seeds, per_plan = [], [], {}, {}
    for world in worlds(held_out=True, splits=(SPLIT,)):
        plan = world.floor_plan.name
        if per_plan.get(plan, 0) >= worlds_per_plan:
            continue
        per_plan[plan] = per_plan.get(plan, 0) + 1
        look = Appearance.textured(appearance_seed("eval", len(flat) // views))  # world k: evaluation seed k
        seeds.setdefault(plan, []).append(look.seed)
        cells = sorted(world.floor_plan.reachable)
        for _ in range(views):
            cx, cz = cells[rng.integers(len(cells))]
            world.agent.x, world.agent.z = cx * 0.25, cz * 0.25
            world.agent.rotation = int(rng.integers(4)) * 90
            world.agent.horizon = int(rng.choice(HORIZONS, p=HORIZON_P))
            for out, appearance in ((flat, FLAT), (textured, look)):
                rgb, depth, seg, ids = render_frames(world, appearance=appearance)
                out.append((rgb, depth, class_labels(seg, ids, world), world.agent.horizon,
                            world.agent.camera_height, plan))
    return frame_set(flat, source="flat"), frame_set(textured, source="textured"), seeds


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--worlds-per-plan", type=int, default=3)
    parser.add_argument("--views", type=int, default=2)
    parser.add_argument("--seed", type=int, default=EVAL_SEED, help="seed of the views (poses)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    t0 = time.perf_counter()
    flat, textured, seeds = frames(args.worlds_per_plan, args.views, args.seed)
    assert np.array_equal(flat.labels, textured.labels) and np.array_equal(flat.depth, textured.depth)
    results = {name: evaluate(data) for name, data in (("flat", flat), ("textured", textured))}
    if args.json:
        print(json.dumps({"split": SPLIT, "appearance_seeds": seeds, **results}, indent=2))
        return
    print(f"frames: {len(flat)} per appearance, 300 x 300, {SPLIT} floor plans {sorted(seeds)}; "
          f"evaluation appearance seeds {seeds}")
    for name, r in results.items():
        print(f"{name:9s}: mIoU {r['miou']:.3f}   pixel accuracy {r['pixel_accuracy']:.3f}   "
              f"depth abs-rel {r['depth_abs_rel']:.3f}   ({len(r['per_class_iou'])} classes present)")
    ratio = results["textured"]["miou"] / max(results["flat"]["miou"], 1e-9)
    print(f"textured / flat mIoU: x{ratio:.2f}; target: the flat-colour net below 0.4 on textured frames -> "
          f"{'met' if results['textured']['miou'] < 0.4 else 'NOT met'}   ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
