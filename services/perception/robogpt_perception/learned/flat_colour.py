"""The flat-colour net, the one the package's `weights/` hold (trained before the textured
renderer; its training code is gone: `robogpt train perception` trains model.PerceptionUNet).
Segmentation: `PixelNet`, a per-pixel MLP on a pixel's colour (plus its Fourier features), run once
per distinct colour of the frame; depth: a depth-only U-Net (`TinyUNet`, 75 x 75 output). On flat frames colour fixes the type, so it scores mIoU 1.000 there; on textured frames it
falls apart (docs/perception.md). It stays the shipped net until a PerceptionUNet run meets the
issue 22 targets: the simulator's default appearance is flat, and every learned-perception run uses it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from robogpt_perception.learned import model as m

SEG_KIND = "pixel-mlp on colour + 5 Fourier octaves"
PIXEL_OCTAVES = 5
PIXEL_HIDDEN = 64


class PixelNet(nn.Module):
    """Class logits of single pixels from their colour: (P, 3) in [-1, 1] -> (P, classes)."""

    def __init__(self, out_channels: int, hidden: int = PIXEL_HIDDEN, octaves: int = PIXEL_OCTAVES) -> None:
        super().__init__()
        self.octaves = octaves
        self.mlp = nn.Sequential(nn.Linear(3 * (1 + 2 * octaves), hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, hidden), nn.ReLU(inplace=True), nn.Linear(hidden, out_channels))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        scaled = [x * (math.pi * 2**k) for k in range(self.octaves)]
        return self.mlp(torch.cat([x, *(f(v) for v in scaled for f in (torch.sin, torch.cos))], 1))


class TinyUNet(nn.Module):
    """Depth only: (N, 5, 150, 150) -> (N, 1, 75, 75) log-depth residual."""

    def __init__(self, widths: tuple[int, ...] = (12, 24, 48, 64)) -> None:
        super().__init__()
        w0, w1, w2, w3 = widths
        self.stem = m.block(3 + m.PRIOR_CHANNELS, w0)
        self.down1 = m.block(w0, w1, 2)
        self.down2 = m.block(w1, w2, 2)
        self.down3 = m.block(w2, w3, 2)
        self.up2 = m.block(w3 + w2, w2)
        self.up1 = m.block(w2 + w1 + w0, w1)
        self.head = nn.Conv2d(w1, 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        s0 = self.stem(x)
        s1 = self.down1(s0)
        s2 = self.down2(s1)
        s3 = self.down3(s2)
        u2 = self.up2(torch.cat([F.interpolate(s3, size=s2.shape[-2:], mode="bilinear", align_corners=False), s2], 1))
        u1 = F.interpolate(u2, size=s1.shape[-2:], mode="bilinear", align_corners=False)
        u1 = self.up1(torch.cat([u1, s1, F.avg_pool2d(s0, 2, ceil_mode=True)[..., : s1.shape[-2], : s1.shape[-1]]], 1))
        return self.head(u1)


def load_nets(weights_dir: Path, card: dict) -> tuple[PixelNet, TinyUNet]:
    seg = m.load_state(PixelNet(len(m.classes())), weights_dir / "segmentation.safetensors")
    return seg, m.load_state(TinyUNet(tuple(card["widths"])), weights_dir / "depth.safetensors")


def segment(pixel_net: PixelNet, rgb: np.ndarray) -> np.ndarray:
    """Class index (N, H, W) int64 of every pixel of uint8 RGB (N, H, W, 3), once per distinct colour."""
    rgb64 = rgb.astype(np.int64)
    unique, inverse = np.unique((rgb64[..., 0] << 16) | (rgb64[..., 1] << 8) | rgb64[..., 2], return_inverse=True)
    colours = np.stack([(unique >> 16) & 255, (unique >> 8) & 255, unique & 255], 1).astype(np.float32)
    with torch.no_grad():
        per_colour = pixel_net(torch.from_numpy(colours).div(127.5).sub(1.0)).argmax(1).numpy()
    return per_colour[inverse.reshape(rgb.shape[:-1])]


def infer(seg: PixelNet, depth: TinyUNet, rgb: torch.Tensor, out_hw: tuple[int, int],
          horizons: Sequence[float], camera_heights: Sequence[float]) -> m.Prediction:
    labels = torch.from_numpy(segment(seg, rgb.numpy()))
    if tuple(labels.shape[-2:]) != tuple(out_hw):
        labels = F.interpolate(labels[:, None].float(), size=out_hw, mode="nearest")[:, 0].long()
    return m.Prediction(labels, torch.ones(labels.shape), m.predict_depth(depth, rgb, out_hw, horizons, camera_heights))
