"""Pre- and post-processing of an ultralytics segmentation model (YOLOv8-seg / YOLO11-seg / FastSAM)
exported to TorchScript, written here so ultralytics itself is not needed at run time.

Layout (ultralytics `Segment` head in export mode), for an input of (1, 3, H, W) RGB in [0, 1]:

- `preds` (1, 4 + nc + nm, N): per anchor, the box centre x, y, width, height in input pixels,
  nc class scores (already sigmoid) and nm mask coefficients;
- `protos` (1, nm, H / 4, W / 4): the mask prototypes.

An NMS-free (`end2end`, YOLO26) export gives `preds` (1, max_det, 6 + nm) instead: x0, y0, x1, y1
in input pixels, score, class index, nm coefficients; NMS is then skipped.

Steps, as ultralytics' `LetterBox`, `ops.non_max_suppression` and `ops.process_mask_native` do them:
letterbox the frame to (H, W) (scale to fit, centre, pad with grey 114); keep anchors whose best
class score passes `conf`; class-aware greedy NMS at `iou`; at most `max_det` detections; each
mask = coefficients @ prototypes, sampled bilinearly at the frame's pixels (so the letterbox is
undone in one step), cropped to the box in frame coordinates, foreground where the logit > 0
(sigmoid > 0.5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch.nn import functional as F

PAD_VALUE = 114
MAX_NMS = 3000  # candidates kept (best scores first) before NMS
MAX_WH = 7680.0  # box offset per class for class-aware NMS, as ultralytics


@dataclass(frozen=True)
class Letterbox:
    scale: float  # input pixels per frame pixel
    pad_x: float  # left padding in input pixels
    pad_y: float
    input_hw: tuple[int, int]  # the model's input (H, W)


@dataclass(frozen=True)
class Detections:
    boxes: torch.Tensor  # (K, 4) x0, y0, x1, y1 in frame pixels
    scores: torch.Tensor  # (K,)
    classes: torch.Tensor  # (K,) int64
    masks: torch.Tensor  # (K, h, w) bool, the frame's shape


def letterbox(rgb: np.ndarray, imgsz: tuple[int, int]) -> tuple[torch.Tensor, Letterbox]:
    """uint8 (h, w, 3) -> float (1, 3, H, W) in [0, 1], fitted into imgsz = (H, W) and centred."""
    h, w = rgb.shape[:2]
    H, W = imgsz
    r = min(H / h, W / w)
    nh, nw = round(h * r), round(w * r)
    x = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float()
    if (nh, nw) != (h, w):
        x = F.interpolate(x, size=(nh, nw), mode="bilinear", align_corners=False)
    dh, dw = (H - nh) / 2, (W - nw) / 2
    top, left = round(dh - 0.1), round(dw - 0.1)
    out = torch.full((1, 3, H, W), float(PAD_VALUE))
    out[..., top:top + nh, left:left + nw] = x
    # the scale actually applied along each axis is nw / w and nh / h; they agree to a pixel
    return out.div_(255.0), Letterbox(scale=r, pad_x=float(left), pad_y=float(top), input_hw=(H, W))


def box_iou(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    lt = torch.maximum(a[:, None, :2], b[None, :, :2])
    rb = torch.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = (rb - lt).clamp(min=0).prod(-1)
    area_a = (a[:, 2:] - a[:, :2]).clamp(min=0).prod(-1)
    area_b = (b[:, 2:] - b[:, :2]).clamp(min=0).prod(-1)
    return inter / (area_a[:, None] + area_b[None] - inter).clamp(min=1e-9)


def nms(boxes: torch.Tensor, scores: torch.Tensor, iou: float) -> torch.Tensor:
    """Indices of the boxes kept by greedy NMS, best score first."""
    order = scores.argsort(descending=True)
    overlaps = box_iou(boxes[order], boxes[order]) > iou
    suppressed = torch.zeros(len(order), dtype=torch.bool)
    keep = []
    for i in range(len(order)):
        if suppressed[i]:
            continue
        keep.append(i)
        suppressed |= overlaps[i]
    return order[torch.tensor(keep, dtype=torch.long)]


def decode(preds: torch.Tensor, protos: torch.Tensor, box: Letterbox, frame_hw: tuple[int, int], *,
           conf: float, iou: float, max_det: int, end2end: bool = False) -> Detections:
    """Detections with masks at the frame's resolution from one image's raw outputs."""
    nm = protos.shape[1]
    if end2end:
        p = preds[0].float()  # (K, 6 + nm), already without duplicates
        p = p[p[:, 4] > conf][:max_det]
        boxes_in, scores, classes, coeffs = p[:, :4], p[:, 4], p[:, 5].long(), p[:, 6:]
    else:
        p = preds[0].float().T  # (N, 4 + nc + nm)
        nc = p.shape[1] - 4 - nm
        scores, classes = p[:, 4:4 + nc].max(1)
        keep = scores > conf
        p, scores, classes = p[keep], scores[keep], classes[keep]
        if len(p) > MAX_NMS:
            top = scores.topk(MAX_NMS).indices
            p, scores, classes = p[top], scores[top], classes[top]
        xy, wh = p[:, :2], p[:, 2:4]
        boxes_in = torch.cat([xy - wh / 2, xy + wh / 2], 1)  # input pixels
        kept = nms(boxes_in + classes[:, None].float() * MAX_WH, scores, iou)[:max_det]
        boxes_in, scores, classes, coeffs = boxes_in[kept], scores[kept], classes[kept], p[kept, 4 + nc:]
    h, w = frame_hw
    offset = torch.tensor([box.pad_x, box.pad_y, box.pad_x, box.pad_y])
    boxes = ((boxes_in - offset) / box.scale).clamp(min=0)
    boxes[:, 0::2] = boxes[:, 0::2].clamp(max=w)
    boxes[:, 1::2] = boxes[:, 1::2].clamp(max=h)
    if len(scores) == 0:
        return Detections(boxes, scores, classes, torch.zeros((0, h, w), dtype=torch.bool))
    return Detections(boxes, scores, classes, masks_at_frame(coeffs, protos[0].float(), box, boxes, frame_hw))


def masks_at_frame(coeffs: torch.Tensor, protos: torch.Tensor, box: Letterbox, boxes: torch.Tensor,
                   frame_hw: tuple[int, int]) -> torch.Tensor:
    """(K, h, w) bool: sigmoid(coeffs @ protos) > 0.5 at each frame pixel's centre, inside its box."""
    nm, mh, mw = protos.shape
    logits = (coeffs @ protos.reshape(nm, -1)).reshape(-1, 1, mh, mw)
    h, w = frame_hw
    H, W = box.input_hw
    # frame pixel centre -> input pixel -> normalised proto coordinate (align_corners=False)
    xs = ((torch.arange(w) + 0.5) * box.scale + box.pad_x) / W * 2 - 1
    ys = ((torch.arange(h) + 0.5) * box.scale + box.pad_y) / H * 2 - 1
    grid = torch.stack(torch.meshgrid(xs, ys, indexing="xy"), -1)[None].expand(len(coeffs), h, w, 2)
    sampled = F.grid_sample(logits, grid.float(), mode="bilinear", align_corners=False)[:, 0]
    cols = torch.arange(w).float()[None, None, :]  # as ultralytics' crop_mask: pixel index in [x0, x1)
    rows = torch.arange(h).float()[None, :, None]
    x0, y0, x1, y1 = (boxes[:, k, None, None] for k in range(4))
    inside = (cols >= x0) & (cols < x1) & (rows >= y0) & (rows < y1)
    return (sampled > 0) & inside
