"""`robogpt perception eval`: mIoU, per-class IoU and depth abs-rel on held-out floor plans.

Frames: given by the caller; the CLI renders two views of every held-out world (floor plans whose
number is a multiple of 5; none was trained on) at the full 300 x 300, seed fixed
(`evaluation_frames` of the CLI's builders/perception_frames.py). IoU per class over all frames together;
mIoU over the classes present in the ground truth; abs-rel = mean |d - d*| / d* over all pixels.
`rgb_noise` > 0 adds uniform integer noise in [-rgb_noise, rgb_noise] to every RGB value (seeded), a
probe of how much the segmentation leans on the renderer's exact colours.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from robogpt_perception.learned.data import FrameSource, resolve
from robogpt_perception.learned.model import classes, load, predict

EVAL_SEED = 1234  # of the evaluation frames the CLI renders, and of the RGB noise


def evaluate(frames: FrameSource, weights_dir: Path | None = None, *, seed: int = EVAL_SEED, threads: int = 1,
             rgb_noise: int = 0) -> dict:
    """The weights in `weights_dir` (default: the package's) on `frames` (a FrameSet, or a function
    building one, called once the weights have loaded); `seed` seeds the RGB noise."""
    import torch

    torch.set_num_threads(threads)
    seg, depth, card = load(weights_dir)
    data = resolve(frames)
    if rgb_noise > 0:
        noise = np.random.default_rng(seed).integers(-rgb_noise, rgb_noise + 1, size=data.rgb.shape)
        data.rgb = np.clip(data.rgb.astype(np.int16) + noise, 0, 255).astype(np.uint8)
    n_cls = len(classes())
    confusion = np.zeros((n_cls, n_cls), dtype=np.int64)
    abs_rel_sum, pixels, seconds = 0.0, 0, 0.0
    for k in range(0, len(data), 8):
        rgb = torch.from_numpy(data.rgb[k:k + 8])
        t = time.perf_counter()
        labels, d = predict(seg, depth, rgb, data.rgb.shape[1:3], data.horizons[k:k + 8], data.camera_heights[k:k + 8])
        seconds += time.perf_counter() - t
        gt = data.labels[k:k + 8].astype(np.int64)
        confusion += np.bincount(gt.ravel() * n_cls + labels.numpy().ravel(), minlength=n_cls * n_cls).reshape(n_cls, n_cls)
        gd = data.depth[k:k + 8]
        ok = gd > 0
        abs_rel_sum += float((np.abs(d.numpy()[ok] - gd[ok]) / gd[ok]).sum())
        pixels += int(ok.sum())
    inter = np.diag(confusion)
    union = confusion.sum(0) + confusion.sum(1) - inter
    present = confusion.sum(1) > 0
    iou = {classes()[i]: round(float(inter[i] / union[i]), 4) for i in np.nonzero(present)[0]}
    return {
        "frames": len(data), "floor_plans": len(set(data.floor_plans)),
        "miou": round(float(np.mean(list(iou.values()))), 4),
        "pixel_accuracy": round(float(inter.sum() / confusion.sum()), 4),
        "depth_abs_rel": round(abs_rel_sum / max(pixels, 1), 4),
        "per_class_iou": dict(sorted(iou.items(), key=lambda kv: -kv[1])),
        "ms_per_frame": round(1000 * seconds / max(len(data), 1), 1), "rgb_noise": rgb_noise,
        "weights": {"train_frames": card.get("train_frames"), "steps": card.get("steps")},
    }
