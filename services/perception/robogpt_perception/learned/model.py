"""The `learned` backend's network: `PerceptionUNet`, one small U-Net on RGB (plus the camera's ray
geometry) with two heads, per-pixel class logits (background + every ontology type) and log-depth,
at 150 x 150 (half the frame side; the RGB is area-averaged to it, the outputs upsampled bilinearly
to the frame). Instances are the connected components of each predicted class (instances.py).
`robogpt train perception` trains it and writes safetensors (float16) beside a JSON card.

Why one trunk for both: on two CPU cores a shared encoder–decoder halves the training and inference
cost, and the two tasks help each other (where the floor ends is where an object starts). The
segmentation head plays FastSAM's part and the type classifier's at once: on the textured renderer
(robogpt_simulator.appearance) colours overlap across types, so the net must use shape and context.
The class head is a 3 x 3 conv (HEAD_WIDTH channels, on the last two decoder levels) before the 1 x 1
logits, not a 1 x 1 conv on 16 channels for 119 classes.

The net also sees, per pixel, the vertical component of the camera ray and the log of the planar
depth at which the ray would meet the floor (`ray_prior`, from robogpt_shared.geometry; the robot knows
its pitch and eye height). Depth is predicted as a residual over that floor prior capped at 3 m, so it
only has to learn where and by how much the scene is not floor.

The weights the package ships in `weights/` are still the flat-colour net (flat_colour.py: a
per-colour MLP and a depth-only U-Net, trained on flat colours): the two PerceptionUNet runs that fit
this machine's CPU budget did not learn the textured frames (docs/perception.md), so it was not
shipped. `load` reads either kind, by the card's `segmentation` field.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

import numpy as np
import torch
from robogpt_shared.geometry import Camera, Pose, pixel_rays
from robogpt_shared.ontology.model import load_ontology
from torch import nn
from torch.nn import functional as F

INPUT_SIDE = 150
WIDTHS = (16, 32, 64, 96)
HEAD_WIDTH = 48  # the class head's hidden channels (a 3 x 3 conv before the 1 x 1 logits)
BACKGROUND = "background"
MIN_DEPTH, MAX_DEPTH = 0.05, 12.0
SEG_KIND = "unet: rgb + ray prior -> class logits (3x3 head) and log-depth, shared trunk"
PRIOR_CHANNELS = 2
BASE_CAP = 3.0
PRIOR_KIND = "floor, residual base capped at 3 m"


@cache
def classes() -> tuple[str, ...]:
    """Class 0 is the room (floor, walls, ceiling); then every ontology type, sorted."""
    return (BACKGROUND, *sorted(load_ontology().objects))


def block(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride=stride, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
    )


def _up(x: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    return F.interpolate(x, size=like.shape[-2:], mode="bilinear", align_corners=False)


class PerceptionUNet(nn.Module):
    """(N, 3 + PRIOR_CHANNELS, h, w) -> class logits (N, C, h, w) and a log-depth residual (N, 1, h, w)."""

    def __init__(self, n_classes: int, widths: tuple[int, ...] = WIDTHS, head_width: int = HEAD_WIDTH) -> None:
        super().__init__()
        w0, w1, w2, w3 = widths
        self.stem = block(3 + PRIOR_CHANNELS, w0)  # 150
        self.down1 = block(w0, w1, 2)  # 75
        self.down2 = block(w1, w2, 2)  # 38
        self.down3 = block(w2, w3, 2)  # 19
        self.up2 = block(w3 + w2, w2)
        self.up1 = block(w2 + w1, w1)
        self.up0 = block(w1 + w0, w0)
        self.seg_head = nn.Sequential(
            nn.Conv2d(w0 + w1, head_width, 3, padding=1, bias=False), nn.BatchNorm2d(head_width), nn.ReLU(inplace=True),
            nn.Conv2d(head_width, n_classes, 1))
        self.depth_head = nn.Conv2d(w0, 1, 1)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        s0 = self.stem(x)
        s1 = self.down1(s0)
        s2 = self.down2(s1)
        s3 = self.down3(s2)
        u2 = self.up2(torch.cat([_up(s3, s2), s2], 1))
        u1 = self.up1(torch.cat([_up(u2, s1), s1], 1))
        u0 = self.up0(torch.cat([_up(u1, s0), s0], 1))
        return self.seg_head(torch.cat([u0, _up(u1, u0)], 1)), self.depth_head(u0)


def normalise(rgb: torch.Tensor) -> torch.Tensor:
    """uint8 (N, H, W, 3) -> float (N, 3, H, W) in [-1, 1]."""
    return rgb.permute(0, 3, 1, 2).float().div(127.5).sub(1.0)


@cache
def _ray_prior(horizon: float, camera_height: float, side: int) -> np.ndarray:
    _, dirs = pixel_rays(Pose(x=0.0, z=0.0, horizon=horizon, camera_height=camera_height), Camera(side, side))
    vertical = dirs[..., 1] / np.linalg.norm(dirs, axis=-1)
    with np.errstate(divide="ignore"):
        floor = np.where(dirs[..., 1] < 0, camera_height / -dirs[..., 1], MAX_DEPTH)
    prior = np.stack([vertical, np.log(np.clip(floor, MIN_DEPTH, MAX_DEPTH))]).astype(np.float32)
    prior.setflags(write=False)
    return prior


def ray_prior(horizons: Sequence[float], camera_heights: Sequence[float], side: int = INPUT_SIDE) -> torch.Tensor:
    """(N, 2, side, side): per pixel, the ray's vertical component and log floor depth (metres)."""
    return torch.from_numpy(np.stack([_ray_prior(round(float(h), 3), round(float(c), 4), side)
                                      for h, c in zip(horizons, camera_heights, strict=True)]))


def net_input(x: torch.Tensor, prior: torch.Tensor) -> torch.Tensor:
    """The network's input: normalised RGB, the vertical ray component, the scaled floor prior."""
    return torch.cat([x, prior[:, :1], prior[:, 1:] / math.log(MAX_DEPTH)], 1)


depth_input = net_input  # the flat-colour baseline's depth net takes the same input


def log_depth_of(net_out: torch.Tensor, prior: torch.Tensor) -> torch.Tensor:
    """(N, 1, h, w) net output -> (N, h, w) log-depth: the residual over the (resized) floor prior,
    capped at BASE_CAP metres so rays that miss the floor start from a room-sized guess."""
    base = prior[:, 1:].clamp(max=math.log(BASE_CAP))
    if base.shape[-2:] != net_out.shape[-2:]:
        base = F.interpolate(base, size=net_out.shape[-2:], mode="area")
    return (base + net_out)[:, 0]


def default_weights_dir() -> Path:
    return Path(str(resources.files("robogpt_perception.learned").joinpath("weights")))


def state_of(net: nn.Module) -> dict[str, torch.Tensor]:
    return {k: v.detach().to(torch.float16).contiguous() for k, v in net.state_dict().items()
            if v.dtype.is_floating_point}


def save(net: PerceptionUNet, out_dir: Path, card: dict) -> None:
    from safetensors.torch import save_file

    out_dir.mkdir(parents=True, exist_ok=True)
    save_file(state_of(net), str(out_dir / "perception.safetensors"))
    (out_dir / "card.json").write_text(json.dumps({**card, "classes": list(classes()), "widths": list(WIDTHS),
                                                   "head_width": HEAD_WIDTH,
                                                   "input_side": INPUT_SIDE, "depth_prior": PRIOR_KIND,
                                                   "segmentation": SEG_KIND}, indent=2) + "\n")


def load_state(net: nn.Module, path: Path) -> nn.Module:
    from safetensors.torch import load_file

    state = {k: v.float() for k, v in load_file(str(path)).items()}
    missing, unexpected = net.load_state_dict(state, strict=False)
    if unexpected or any(not k.endswith("num_batches_tracked") for k in missing):
        raise ValueError(f"{path.name} does not fit the network: missing {missing}, unexpected {unexpected}")
    return net.eval()


def load(weights_dir: Path | None = None) -> tuple[nn.Module, nn.Module, dict]:
    """(segmentation net, depth net, card); for PerceptionUNet weights both are the same module."""
    weights_dir = weights_dir or default_weights_dir()
    card = json.loads((weights_dir / "card.json").read_text())
    if tuple(card["classes"]) != classes():
        raise ValueError("the weights were trained for another class list (the ontology changed): retrain")
    if card.get("depth_prior") != PRIOR_KIND:
        raise ValueError(f"the weights were trained with depth prior {card.get('depth_prior')!r}, "
                         f"not {PRIOR_KIND!r}: retrain")
    from robogpt_perception.learned import flat_colour

    if card.get("segmentation") == flat_colour.SEG_KIND:
        seg, depth = flat_colour.load_nets(weights_dir, card)
        return seg, depth, card
    if card.get("segmentation") != SEG_KIND:
        raise ValueError(f"the weights hold segmentation {card.get('segmentation')!r}, not {SEG_KIND!r}: retrain")
    net = load_state(PerceptionUNet(len(classes()), tuple(card["widths"]), card.get("head_width", HEAD_WIDTH)), weights_dir / "perception.safetensors")
    return net, net, card


@dataclass
class Prediction:
    labels: torch.Tensor  # (N, H, W) int64 class index
    confidence: torch.Tensor  # (N, H, W) float: the softmax probability of the chosen class
    depth: torch.Tensor  # (N, H, W) metres


def _inputs(rgb: torch.Tensor, horizons: Sequence[float], camera_heights: Sequence[float]) -> torch.Tensor:
    x = normalise(rgb)
    if x.shape[-2:] != (INPUT_SIDE, INPUT_SIDE):
        x = F.interpolate(x, size=(INPUT_SIDE, INPUT_SIDE), mode="area")
    return x, ray_prior(horizons, camera_heights)


def _to_metres(log_depth: torch.Tensor, out_hw: tuple[int, int]) -> torch.Tensor:
    log_depth = F.interpolate(log_depth[:, None], size=out_hw, mode="bilinear", align_corners=False)[:, 0]
    return log_depth.exp().clamp(MIN_DEPTH, MAX_DEPTH)


@torch.no_grad()
def infer(seg: nn.Module, depth: nn.Module, rgb: torch.Tensor, out_hw: tuple[int, int],
          horizons: Sequence[float], camera_heights: Sequence[float]) -> Prediction:
    """Classes, their confidence and depth at `out_hw` for uint8 RGB (N, h, w, 3) seen with these
    camera horizons (degrees) and eye heights (metres)."""
    if not isinstance(seg, PerceptionUNet):
        from robogpt_perception.learned import flat_colour

        return flat_colour.infer(seg, depth, rgb, out_hw, horizons, camera_heights)
    x, prior = _inputs(rgb, horizons, camera_heights)
    logits, residual = seg(net_input(x, prior))
    probs = F.interpolate(logits, size=out_hw, mode="bilinear", align_corners=False).softmax(1)
    confidence, labels = probs.max(1)
    return Prediction(labels, confidence, _to_metres(log_depth_of(residual, prior), out_hw))


def predict(seg: nn.Module, depth: nn.Module, rgb: torch.Tensor, out_hw: tuple[int, int],
            horizons: Sequence[float], camera_heights: Sequence[float]) -> tuple[torch.Tensor, torch.Tensor]:
    """Class index (N, H, W) and depth in metres (N, H, W) at `out_hw` (see `infer`)."""
    p = infer(seg, depth, rgb, out_hw, horizons, camera_heights)
    return p.labels, p.depth


@torch.no_grad()
def predict_depth(depth: nn.Module, rgb: torch.Tensor, out_hw: tuple[int, int], horizons: Sequence[float],
                  camera_heights: Sequence[float]) -> torch.Tensor:
    """Depth in metres (N, H, W) at `out_hw` for uint8 RGB (N, h, w, 3)."""
    x, prior = _inputs(rgb, horizons, camera_heights)
    out = depth(net_input(x, prior))
    residual = out[1] if isinstance(out, tuple) else out
    return _to_metres(log_depth_of(residual, prior), out_hw)
