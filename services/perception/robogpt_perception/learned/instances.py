"""Instance grouping and instance AP for the per-pixel segmentation.

Predicted instances are the connected components (4-connected) of each predicted non-background
class, of at least MIN_PIXELS pixels; a component's score is the mean softmax confidence of its
pixels. Ground-truth instances are the simulator's instance ids (one per object), non-background.

AP@0.5 (`instance_ap`): per class, every predicted instance of all frames in order of score is a true
positive when it overlaps a not yet matched ground-truth instance of its class, in its frame, with
IoU >= 0.5 (the best such one), else a false positive; ground-truth instances of under MIN_PIXELS
visible pixels are ignored (a prediction matching one counts as neither). AP is the area under the
precision-recall curve with precision made non-increasing (VOC's all-point AP); the reported figure is
the mean over the classes with at least one ground-truth instance. Two touching objects of one type
form one component, so they cost a miss: the figure measures the grouping as well as the classes.
"""

from __future__ import annotations

import cv2
import numpy as np

MIN_PIXELS = 16
IOU = 0.5


def components(labels: np.ndarray, confidence: np.ndarray | None = None,
               min_pixels: int = MIN_PIXELS) -> tuple[np.ndarray, list[tuple[int, float, int]]]:
    """(ids (H, W) int32, 0 = none, [(class, score, pixels) of id k at index k - 1]) of one frame."""
    ids = np.zeros(labels.shape, dtype=np.int32)
    found: list[tuple[int, float, int]] = []
    for cls in np.unique(labels):
        if cls == 0:
            continue
        count, comp = cv2.connectedComponents((labels == cls).view(np.uint8), connectivity=4)
        n = count - 1  # label 0 is the rest of the frame
        if n == 0:
            continue
        sizes = np.bincount(comp.ravel(), minlength=n + 1)
        scores = (np.bincount(comp.ravel(), weights=confidence.ravel(), minlength=n + 1) / np.maximum(sizes, 1)
                  if confidence is not None else np.ones(n + 1))
        keep = np.nonzero(sizes[1:] >= min_pixels)[0] + 1
        lut = np.zeros(n + 1, dtype=np.int32)
        lut[keep] = np.arange(len(found) + 1, len(found) + 1 + len(keep))
        ids = np.where(comp > 0, np.maximum(ids, lut[comp]), ids)
        found += [(int(cls), float(scores[k]), int(sizes[k])) for k in keep]
    return ids, found


class APAccumulator:
    """Collects matches frame by frame; `result()` gives AP@0.5 per class and their mean."""

    def __init__(self) -> None:
        self.scored: dict[int, list[tuple[float, bool]]] = {}
        self.positives: dict[int, int] = {}

    def add(self, pred_ids: np.ndarray, preds: list[tuple[int, float, int]], gt_ids: np.ndarray,
            gt_labels: np.ndarray) -> None:
        n_gt = int(gt_ids.max()) + 1
        gt_size = np.bincount(gt_ids.ravel(), minlength=n_gt)
        gt_cls = np.zeros(n_gt, dtype=np.int64)
        gt_cls[gt_ids.ravel()] = gt_labels.ravel()
        valid = [g for g in range(1, n_gt) if gt_size[g] > 0 and gt_cls[g] > 0]
        for g in valid:
            if gt_size[g] >= MIN_PIXELS:
                self.positives[int(gt_cls[g])] = self.positives.get(int(gt_cls[g]), 0) + 1
        if not preds:
            return
        joint = np.bincount(pred_ids.ravel().astype(np.int64) * n_gt + gt_ids.ravel(),
                            minlength=(len(preds) + 1) * n_gt).reshape(len(preds) + 1, n_gt)
        matched: set[int] = set()
        for k in sorted(range(len(preds)), key=lambda i: -preds[i][1]):
            cls, score, size = preds[k]
            best, best_iou = None, IOU
            for g in np.nonzero(joint[k + 1])[0]:
                if g == 0 or gt_cls[g] != cls or g in matched:
                    continue
                iou = joint[k + 1, g] / (size + gt_size[g] - joint[k + 1, g])
                if iou >= best_iou:
                    best, best_iou = int(g), iou
            if best is not None:
                matched.add(best)
                if gt_size[best] < MIN_PIXELS:
                    continue  # an ignored ground-truth instance
            self.scored.setdefault(cls, []).append((score, best is not None))

    def result(self) -> tuple[float, dict[int, float]]:
        per_class = {}
        for cls, n_pos in self.positives.items():
            hits = sorted(self.scored.get(cls, []), key=lambda s: -s[0])
            tp = np.cumsum([h for _, h in hits]) if hits else np.zeros(0)
            precision = tp / np.arange(1, len(hits) + 1) if hits else np.zeros(0)
            recall = tp / n_pos if hits else np.zeros(0)
            p = np.concatenate([[0.0], precision, [0.0]])
            r = np.concatenate([[0.0], recall, [recall[-1] if hits else 0.0]])
            p = np.maximum.accumulate(p[::-1])[::-1]
            per_class[cls] = float(np.sum((r[1:] - r[:-1]) * p[1:]))
        return (float(np.mean(list(per_class.values()))) if per_class else 0.0), per_class
