"""`robogpt perception eval`: segmentation, instance and depth figures of a set of weights on frames,
and the calibration of the confirmed-inventory threshold.

Frames: given by the caller; the CLI renders two views of each of the first 5 worlds of every
unseen_test floor plan at the full 300 x 300, with the evaluation appearance seeds
(`evaluation_frames` of the CLI's builders/perception_frames.py), seed of the views fixed.

* IoU per class over all frames together; mIoU over the classes present in the ground truth.
* AP@0.5 of the instances: connected components of each predicted class (instances.py).
* Depth: abs-rel = mean |d - d*| / d*, and δ<1.25 = the share of pixels with max(d/d*, d*/d) < 1.25,
  over all pixels.
* Confirmed inventory: per frame and type, the type is confirmed when it has at least T predicted
  pixels; the truth is the ground truth with at least GT_CONFIRM pixels (the service's default
  confirm_pixels). T is calibrated on validation frames (`calibrate_confirm`, stored in the weights
  card) and only reported on evaluation frames, as precision and recall.
`rgb_noise` > 0 adds uniform integer noise in [-rgb_noise, rgb_noise] to every RGB value (seeded), a
probe of how much the segmentation leans on exact colours.
"""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path

import numpy as np

from robogpt_perception.learned.data import FrameSet, FrameSource, resolve
from robogpt_perception.learned.instances import APAccumulator, components
from robogpt_perception.learned.model import classes, infer, load

EVAL_SEED = 1234  # of the evaluation frames the CLI renders, and of the RGB noise
GT_CONFIRM = 50  # ground-truth pixels for a type to count as present (PerceptionSettings.confirm_pixels)
THRESHOLDS = (1, 5, 10, 20, 30, 50, 75, 100, 150, 200, 300, 500, 800)
BATCH = 4


def _pixel_counts(labels: np.ndarray) -> np.ndarray:
    """(N, classes) pixels per class and frame."""
    n = len(classes())
    return np.stack([np.bincount(f.ravel(), minlength=n) for f in labels])


def _confirm_scores(pred: np.ndarray, truth: np.ndarray, t: int) -> tuple[float, float, float]:
    """precision, recall, F1 of "type has >= t predicted pixels" against "type has >= GT_CONFIRM"."""
    p, g = pred[:, 1:] >= t, truth[:, 1:] >= GT_CONFIRM
    tp = float((p & g).sum())
    precision, recall = tp / max(float(p.sum()), 1), tp / max(float(g.sum()), 1)
    return precision, recall, 2 * precision * recall / max(precision + recall, 1e-9)


def _predict_all(seg, depth, data: FrameSet, threads: int):
    import torch

    torch.set_num_threads(threads)
    for k in range(0, len(data), BATCH):
        p = infer(seg, depth, torch.from_numpy(data.rgb[k:k + BATCH]), data.rgb.shape[1:3],
                  data.horizons[k:k + BATCH], data.camera_heights[k:k + BATCH])
        yield k, p


def calibrate_confirm(seg, depth, frames: FrameSource, threads: int = 1) -> dict:
    """The confirm threshold T (of THRESHOLDS) with the best F1 on `frames` (validation frames)."""
    data = resolve(frames)
    counts = np.concatenate([_pixel_counts(p.labels.numpy()) for _, p in _predict_all(seg, depth, data, threads)])
    truth = _pixel_counts(data.labels)
    scores = {t: _confirm_scores(counts, truth, t) for t in THRESHOLDS}
    best = max(THRESHOLDS, key=lambda t: (round(scores[t][2], 6), -t))
    return {"confirm_pixels": best, "f1": round(scores[best][2], 4), "precision": round(scores[best][0], 4),
            "recall": round(scores[best][1], 4), "gt_confirm_pixels": GT_CONFIRM, "frames": len(data),
            "floor_plans": sorted(set(data.floor_plans)), "appearance_seeds": _seeds(data), "source": data.source}


def _seeds(data: FrameSet) -> dict[str, list[int | None]]:
    seeds: dict[str, list[int | None]] = {}
    for plan, seed in zip(data.floor_plans, data.appearance_seeds or [None] * len(data), strict=True):
        if seed not in seeds.setdefault(plan, []):
            seeds[plan].append(seed)
    return seeds


def evaluate(frames: FrameSource, weights_dir: Path | None = None, *, seed: int = EVAL_SEED, threads: int = 1,
             rgb_noise: int = 0) -> dict:
    """The weights in `weights_dir` (default: the package's) on `frames` (a FrameSet, or a function
    building one, called once the weights have loaded); `seed` seeds the RGB noise."""
    seg, depth, card = load(weights_dir)
    data = resolve(frames)
    if rgb_noise > 0:
        noise = np.random.default_rng(seed).integers(-rgb_noise, rgb_noise + 1, size=data.rgb.shape)
        data.rgb = np.clip(data.rgb.astype(np.int16) + noise, 0, 255).astype(np.uint8)
    n_cls = len(classes())
    confusion = np.zeros((n_cls, n_cls), dtype=np.int64)
    abs_rel_sum, delta_hits, pixels, seconds = 0.0, 0, 0, 0.0
    ap = APAccumulator()
    counts = []
    t = time.perf_counter()
    for k, p in _predict_all(seg, depth, data, threads):
        seconds += time.perf_counter() - t
        labels, conf, d = p.labels.numpy(), p.confidence.numpy(), p.depth.numpy()
        gt = data.labels[k:k + BATCH].astype(np.int64)
        confusion += np.bincount(gt.ravel() * n_cls + labels.ravel(), minlength=n_cls * n_cls).reshape(n_cls, n_cls)
        gd = data.depth[k:k + BATCH]
        ok = gd > 0
        ratio = d[ok] / gd[ok]
        abs_rel_sum += float(np.abs(ratio - 1).sum())
        delta_hits += int((np.maximum(ratio, 1 / ratio) < 1.25).sum())
        pixels += int(ok.sum())
        counts.append(_pixel_counts(labels))
        if data.instances is not None:
            for j in range(len(labels)):
                ids, preds = components(labels[j], conf[j])
                ap.add(ids, preds, data.instances[k + j], gt[j])
        t = time.perf_counter()
    inter = np.diag(confusion)
    union = confusion.sum(0) + confusion.sum(1) - inter
    present = confusion.sum(1) > 0
    iou = {classes()[i]: round(float(inter[i] / union[i]), 4) for i in np.nonzero(present)[0]}
    result = {
        "frames": len(data), "floor_plans": sorted(set(data.floor_plans)), "source": data.source,
        "appearance_seeds": _seeds(data),
        "miou": round(float(np.mean(list(iou.values()))), 4),
        "pixel_accuracy": round(float(inter.sum() / confusion.sum()), 4),
        "depth_abs_rel": round(abs_rel_sum / max(pixels, 1), 4),
        "depth_delta_1_25": round(delta_hits / max(pixels, 1), 4),
        "per_class_iou": dict(sorted(iou.items(), key=lambda kv: -kv[1])),
        "ms_per_frame": round(1000 * seconds / max(len(data), 1), 1), "rgb_noise": rgb_noise,
        "weights": {"segmentation": card.get("segmentation"), "train_frames": card.get("train_frames"),
                    "steps": card.get("steps"), "trained_on": card.get("trained_on")},
    }
    if data.instances is not None:
        mean_ap, per_class = ap.result()
        result["instance_ap50"] = round(mean_ap, 4)
        result["per_class_ap50"] = {classes()[c]: round(v, 4) for c, v in sorted(per_class.items(),
                                                                                 key=lambda kv: -kv[1])}
        result["gt_instances"] = sum(ap.positives.values())
    threshold = (card.get("calibration") or {}).get("confirm_pixels")
    if threshold is not None:
        precision, recall, f1 = _confirm_scores(np.concatenate(counts), _pixel_counts(data.labels), threshold)
        result["confirm"] = {"confirm_pixels": threshold, "calibrated_on": card["calibration"].get("floor_plans"),
                             "precision": round(precision, 4), "recall": round(recall, 4), "f1": round(f1, 4)}
    result["classes_present"] = len(iou)
    result["frames_per_plan"] = dict(Counter(data.floor_plans))
    return result
