"""How far a per-mask type classifier gets on textured frames when the masks and the depth are right
(issue 22: the paper's shape, class-agnostic masks followed by a classifier of each mask's type).

    .venv/bin/python bench/perception_mask_classifier.py [--worlds 400] [--epochs 300] [--json]

An upper-bound experiment, not a backend: each ground-truth instance of a frame (the simulator's
instance ids, >= 16 pixels) is one mask, and its features come from the ground-truth depth: the 3D
points of its pixels (unprojected with the camera's pitch and eye height) give the height above the
floor of its bottom, middle and top (5th / 50th / 95th percentile), its width and depth extent, its
distance; the mask gives its area, box and fill and whether it touches the frame's edge; the RGB its
mean and spread per channel. A 2-layer MLP (256 wide) over all 119 classes is trained on the textured
training frames (train floor plans, appearance_seed("train", k)) and scored on the textured
evaluation frames (unseen_test floor plans, the evaluation seeds) as the type accuracy of each
instance: over all classes, and with the logits restricted to the types of the frame's floor plan
(what the map's channels already know, robogpt_perception.channels.scene_types).

What it says: the type of a box is learnable from geometry and colour in seconds on a CPU once the
masks and the depth are there, so the two missing parts of a learned pipeline on textured frames are
class-agnostic masks and depth (docs/perception.md).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch
from robogpt_perception.channels import scene_types
from robogpt_perception.learned.data import FrameSet
from robogpt_perception.learned.model import classes
from robogpt_shared.geometry import Camera, Pose, unproject

from robogpt_cli.builders import perception_frames as pf

SIDE = 150
MIN_PIXELS = 16


def features(fs: FrameSet) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(features (n, 24), class (n,), floor plan of each) of every ground-truth instance."""
    xs, ys, plans = [], [], []
    for i in range(len(fs)):
        pose = Pose(x=0.0, z=0.0, horizon=float(fs.horizons[i]), camera_height=float(fs.camera_heights[i]))
        points = unproject(fs.depth[i].astype(np.float64), pose, Camera(SIDE, SIDE))
        inst, lab, rgb = fs.instances[i], fs.labels[i], fs.rgb[i].astype(np.float32) / 255
        for g in np.unique(inst):
            m = inst == g
            cls = int(np.bincount(lab[m]).argmax())
            p = points[m]
            p = p[np.isfinite(p).all(1)]
            if cls == 0 or m.sum() < MIN_PIXELS or len(p) < 8:
                continue
            y, rows, cols, colour = p[:, 1], *np.nonzero(m), rgb[m]
            lo, mid, hi = np.percentile(y, (5, 50, 95))
            box = (np.ptp(rows) + 1) * (np.ptp(cols) + 1)
            xs.append([lo, mid, hi, hi - lo, np.ptp(p[:, 0]), np.ptp(p[:, 2]), np.median(np.hypot(p[:, 0], p[:, 2])),
                       np.log(m.sum()), rows.min() / SIDE, rows.max() / SIDE, cols.min() / SIDE, cols.max() / SIDE,
                       m.sum() / box, *colour.mean(0), *colour.std(0), rows.min() == 0, rows.max() == SIDE - 1,
                       cols.min() == 0, cols.max() == SIDE - 1])
            ys.append(cls)
            plans.append(fs.floor_plans[i])
    return np.array(xs, np.float32), np.array(ys), plans


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worlds", type=int, default=400, help="training worlds (3 views each)")
    ap.add_argument("--epochs", type=int, default=300)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    torch.manual_seed(0)
    torch.set_num_threads(2)
    t0 = time.perf_counter()
    common = dict(appearance="textured", views_per_world=3, side=SIDE, instances=True)
    train = pf.build("train", seed=0, max_worlds=args.worlds, flat_every=0, **common)
    test = pf.build("eval", seed=pf.EVAL_SEED, **common)
    render_s = time.perf_counter() - t0
    x_tr, y_tr, _ = features(train)
    x_ev, y_ev, plans = features(test)
    mu, sd = x_tr.mean(0), x_tr.std(0) + 1e-6
    xt, xe, yt = torch.tensor((x_tr - mu) / sd), torch.tensor((x_ev - mu) / sd), torch.tensor(y_tr)
    n = len(classes())
    net = torch.nn.Sequential(torch.nn.Linear(xt.shape[1], 256), torch.nn.ReLU(), torch.nn.Linear(256, 256),
                              torch.nn.ReLU(), torch.nn.Linear(256, n))
    opt = torch.optim.Adam(net.parameters(), 2e-3, weight_decay=1e-4)
    t1 = time.perf_counter()
    for _ in range(args.epochs):
        order = torch.randperm(len(xt))
        for k in range(0, len(xt), 256):
            b = order[k:k + 256]
            loss = torch.nn.functional.cross_entropy(net(xt[b]), yt[b])
            opt.zero_grad()
            loss.backward()
            opt.step()
    train_s = time.perf_counter() - t1
    index = {c: i for i, c in enumerate(classes())}
    allowed = torch.full((len(y_ev), n), -1e9)
    for k, plan in enumerate(plans):
        allowed[k, [index[t] for t in scene_types(plan) if t in index]] = 0.0
    with torch.no_grad():
        logits = net(xe)
        out = {
            "train_frames": len(train), "train_instances": len(y_tr), "eval_frames": len(test),
            "eval_instances": len(y_ev), "eval_floor_plans": sorted(set(plans)),
            "train_accuracy": round(float((net(xt).argmax(1) == yt).float().mean()), 4),
            "eval_accuracy_all_classes": round(float((logits.argmax(1).numpy() == y_ev).mean()), 4),
            "eval_accuracy_floor_plan_types": round(float(((logits + allowed).argmax(1).numpy() == y_ev).mean()), 4),
            "render_seconds": round(render_s, 1), "train_seconds": round(train_s, 1),
        }
    if args.json:
        print(json.dumps(out))
        return
    print(f"{out['train_instances']} training instances ({out['train_frames']} textured frames), "
          f"{out['eval_instances']} evaluation instances ({out['eval_frames']} frames of {', '.join(out['eval_floor_plans'])})")
    print(f"type accuracy per instance, oracle masks and depth: {out['eval_accuracy_all_classes']:.3f} over all "
          f"classes, {out['eval_accuracy_floor_plan_types']:.3f} within the floor plan's types "
          f"(train {out['train_accuracy']:.3f}; {out['train_seconds']:.0f} s of training on 2 threads)")


if __name__ == "__main__":
    main()
