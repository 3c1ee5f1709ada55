"""Two small fully convolutional U-Nets on 150 x 150 RGB (half the frame side): one gives class
logits (background + every ontology type), the other log-depth. Outputs are at 75 x 75 and are
upsampled to the frame. Weights live in `weights/` as safetensors (float16), beside a JSON card.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from pathlib import Path

import torch
from robogpt_shared.ontology.model import load_ontology
from torch import nn
from torch.nn import functional as F

INPUT_SIDE = 150
WIDTHS = (12, 24, 48, 64)
BACKGROUND = "background"
MIN_DEPTH, MAX_DEPTH = 0.05, 12.0


@cache
def classes() -> tuple[str, ...]:
    """Class 0 is the room (floor, walls, ceiling); then every ontology type, sorted."""
    return (BACKGROUND, *sorted(load_ontology().objects))


def _block(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride=stride, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
    )


class TinyUNet(nn.Module):
    def __init__(self, out_channels: int, widths: tuple[int, ...] = WIDTHS) -> None:
        super().__init__()
        w0, w1, w2, w3 = widths
        self.stem = _block(3, w0)  # 150
        self.down1 = _block(w0, w1, 2)  # 75
        self.down2 = _block(w1, w2, 2)  # 38
        self.down3 = _block(w2, w3, 2)  # 19
        self.up2 = _block(w3 + w2, w2)
        self.up1 = _block(w2 + w1 + w0, w1)
        self.head = nn.Conv2d(w1, out_channels, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        s0 = self.stem(x)
        s1 = self.down1(s0)
        s2 = self.down2(s1)
        s3 = self.down3(s2)
        u2 = self.up2(torch.cat([F.interpolate(s3, size=s2.shape[-2:], mode="bilinear", align_corners=False), s2], 1))
        u1 = F.interpolate(u2, size=s1.shape[-2:], mode="bilinear", align_corners=False)
        u1 = self.up1(torch.cat([u1, s1, F.avg_pool2d(s0, 2, ceil_mode=True)[..., : s1.shape[-2], : s1.shape[-1]]], 1))
        return self.head(u1)


def normalise(rgb: torch.Tensor) -> torch.Tensor:
    """uint8 (N, H, W, 3) -> float (N, 3, H, W) in [-1, 1]."""
    return rgb.permute(0, 3, 1, 2).float().div(127.5).sub(1.0)


def default_weights_dir() -> Path:
    return Path(str(resources.files("robogpt_perception.learned").joinpath("weights")))


def save(seg: TinyUNet, depth: TinyUNet, out_dir: Path, card: dict) -> None:
    from safetensors.torch import save_file

    out_dir.mkdir(parents=True, exist_ok=True)
    for name, net in (("segmentation", seg), ("depth", depth)):
        state = {k: v.detach().to(torch.float16).contiguous() for k, v in net.state_dict().items()
                 if v.dtype.is_floating_point}
        save_file(state, str(out_dir / f"{name}.safetensors"))
    (out_dir / "card.json").write_text(json.dumps({**card, "classes": list(classes()), "widths": list(WIDTHS),
                                                   "input_side": INPUT_SIDE}, indent=2) + "\n")


def load(weights_dir: Path | None = None) -> tuple[TinyUNet, TinyUNet, dict]:
    from safetensors.torch import load_file

    weights_dir = weights_dir or default_weights_dir()
    card = json.loads((weights_dir / "card.json").read_text())
    if tuple(card["classes"]) != classes():
        raise ValueError("the weights were trained for another class list (the ontology changed): retrain")
    nets = []
    for name, out in (("segmentation", len(classes())), ("depth", 1)):
        net = TinyUNet(out, tuple(card["widths"]))
        state = {k: v.float() for k, v in load_file(str(weights_dir / f"{name}.safetensors")).items()}
        missing, unexpected = net.load_state_dict(state, strict=False)
        if unexpected or any(not k.endswith("num_batches_tracked") for k in missing):
            raise ValueError(f"{name} weights do not fit the network: missing {missing}, unexpected {unexpected}")
        nets.append(net.eval())
    return nets[0], nets[1], card


@torch.no_grad()
def predict(seg: TinyUNet, depth: TinyUNet, rgb: torch.Tensor, out_hw: tuple[int, int]) -> tuple[torch.Tensor, torch.Tensor]:
    """Class index (N, H, W) and depth in metres (N, H, W) at `out_hw` for uint8 RGB (N, h, w, 3)."""
    x = normalise(rgb)
    if x.shape[-2:] != (INPUT_SIDE, INPUT_SIDE):
        x = F.interpolate(x, size=(INPUT_SIDE, INPUT_SIDE), mode="area")
    # classes: bilinear logits at the input side, argmax, then nearest to the frame (cheap: 119 channels)
    logits = F.interpolate(seg(x), size=(INPUT_SIDE, INPUT_SIDE), mode="bilinear", align_corners=False)
    labels = F.interpolate(logits.argmax(1, keepdim=True).float(), size=out_hw, mode="nearest")[:, 0].long()
    log_depth = F.interpolate(depth(x), size=out_hw, mode="bilinear", align_corners=False)[:, 0]
    return labels, log_depth.exp().clamp(MIN_DEPTH, MAX_DEPTH)
