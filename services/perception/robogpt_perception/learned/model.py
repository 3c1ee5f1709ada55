"""Two small networks. Segmentation: `PixelNet`, a per-pixel MLP at the frame's full resolution
that maps each pixel's colour (plus its Fourier features) to class logits (background + every
ontology type); being a function of the colour alone it runs once per distinct colour of the
frame, which is exactly the per-pixel result, at a fraction of the cost. Depth: a fully
convolutional U-Net on 150 x 150 RGB (half the frame side) whose 75 x 75 log-depth is upsampled
to the frame. Weights live in `weights/` as safetensors (float16), beside a JSON card.

Why a per-pixel net suffices for segmentation here: the built-in simulator's box renderer paints
every object in a colour fixed by its type (a hash of the type name, top faces at full colour,
sides at 0.75, no shading or blending), so on its frames a pixel's colour determines its class.
This does not transfer to photographs or AI2-THOR images, where context is needed.

The depth network also sees the camera's ray geometry, which the robot knows from its pose: per
pixel, the vertical component of the ray and the log of the planar depth at which the ray would
meet the floor (`ray_prior`, from robogpt_shared.geometry). It predicts log-depth as a residual
over that floor prior capped at 3 m (rays above the horizon start from 3 m), so it only has to
learn where and by how much the scene is not floor.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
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
    def __init__(self, out_channels: int, widths: tuple[int, ...] = WIDTHS, in_channels: int = 3) -> None:
        super().__init__()
        w0, w1, w2, w3 = widths
        self.stem = _block(in_channels, w0)  # 150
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

    def features(self, x: torch.Tensor) -> torch.Tensor:
        scaled = [x * (math.pi * 2**k) for k in range(self.octaves)]
        return torch.cat([x, *(f(v) for v in scaled for f in (torch.sin, torch.cos))], 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.mlp(self.features(x))


def colour_codes(rgb: np.ndarray) -> np.ndarray:
    """uint8 (..., 3) -> int64 (...) codes r << 16 | g << 8 | b."""
    rgb = rgb.astype(np.int64)
    return (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]


def code_colours(codes: np.ndarray) -> torch.Tensor:
    """int64 (P,) codes -> float (P, 3) colours in [-1, 1] (PixelNet's input)."""
    rgb = np.stack([(codes >> 16) & 255, (codes >> 8) & 255, codes & 255], 1).astype(np.float32)
    return torch.from_numpy(rgb).div(127.5).sub(1.0)


def segment(pixel_net: PixelNet, rgb: np.ndarray) -> np.ndarray:
    """Class index (N, H, W) int64 of every pixel of uint8 RGB (N, H, W, 3), at full resolution."""
    unique, inverse = np.unique(colour_codes(rgb), return_inverse=True)
    with torch.no_grad():
        per_colour = pixel_net(code_colours(unique)).argmax(1).numpy()
    return per_colour[inverse.reshape(rgb.shape[:-1])]


def normalise(rgb: torch.Tensor) -> torch.Tensor:
    """uint8 (N, H, W, 3) -> float (N, 3, H, W) in [-1, 1]."""
    return rgb.permute(0, 3, 1, 2).float().div(127.5).sub(1.0)


PRIOR_CHANNELS = 2
BASE_CAP = 3.0
PRIOR_KIND = "floor, residual base capped at 3 m"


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


def depth_input(x: torch.Tensor, prior: torch.Tensor) -> torch.Tensor:
    """The depth network's input: normalised RGB, the vertical ray component, the scaled floor prior."""
    return torch.cat([x, prior[:, :1], prior[:, 1:] / math.log(MAX_DEPTH)], 1)


def log_depth_of(net_out: torch.Tensor, prior: torch.Tensor) -> torch.Tensor:
    """(N, 1, h, w) net output -> (N, h, w) log-depth: the residual over the (resized) floor prior,
    capped at BASE_CAP metres so rays that miss the floor start from a room-sized guess."""
    base = prior[:, 1:].clamp(max=math.log(BASE_CAP))
    if base.shape[-2:] != net_out.shape[-2:]:
        base = F.interpolate(base, size=net_out.shape[-2:], mode="area")
    return (base + net_out)[:, 0]


def default_weights_dir() -> Path:
    return Path(str(resources.files("robogpt_perception.learned").joinpath("weights")))


def save(seg: PixelNet, depth: TinyUNet, out_dir: Path, card: dict) -> None:
    from safetensors.torch import save_file

    out_dir.mkdir(parents=True, exist_ok=True)
    for name, net in (("segmentation", seg), ("depth", depth)):
        state = {k: v.detach().to(torch.float16).contiguous() for k, v in net.state_dict().items()
                 if v.dtype.is_floating_point}
        save_file(state, str(out_dir / f"{name}.safetensors"))
    (out_dir / "card.json").write_text(json.dumps({**card, "classes": list(classes()), "widths": list(WIDTHS),
                                                   "input_side": INPUT_SIDE, "depth_prior": PRIOR_KIND,
                                                   "segmentation": SEG_KIND},
                                                  indent=2) + "\n")


def load(weights_dir: Path | None = None) -> tuple[PixelNet, TinyUNet, dict]:
    from safetensors.torch import load_file

    weights_dir = weights_dir or default_weights_dir()
    card = json.loads((weights_dir / "card.json").read_text())
    if tuple(card["classes"]) != classes():
        raise ValueError("the weights were trained for another class list (the ontology changed): retrain")
    if card.get("depth_prior") != PRIOR_KIND:
        raise ValueError(f"the weights were trained with depth prior {card.get('depth_prior')!r}, "
                         f"not {PRIOR_KIND!r}: retrain")
    if card.get("segmentation") != SEG_KIND:
        raise ValueError(f"the weights hold segmentation {card.get('segmentation')!r}, not {SEG_KIND!r}: retrain")
    nets = []
    for name in ("segmentation", "depth"):
        net = PixelNet(len(classes())) if name == "segmentation" else TinyUNet(1, tuple(card["widths"]), 3 + PRIOR_CHANNELS)
        state = {k: v.float() for k, v in load_file(str(weights_dir / f"{name}.safetensors")).items()}
        missing, unexpected = net.load_state_dict(state, strict=False)
        if unexpected or any(not k.endswith("num_batches_tracked") for k in missing):
            raise ValueError(f"{name} weights do not fit the network: missing {missing}, unexpected {unexpected}")
        nets.append(net.eval())
    return nets[0], nets[1], card


@torch.no_grad()
def predict(seg: PixelNet, depth: TinyUNet, rgb: torch.Tensor, out_hw: tuple[int, int],
            horizons: Sequence[float], camera_heights: Sequence[float]) -> tuple[torch.Tensor, torch.Tensor]:
    """Class index (N, H, W) and depth in metres (N, H, W) at `out_hw` for uint8 RGB (N, h, w, 3)
    seen with these camera horizons (degrees) and eye heights (metres)."""
    labels = torch.from_numpy(segment(seg, rgb.numpy()))  # at the frame's own resolution
    if tuple(labels.shape[-2:]) != tuple(out_hw):
        labels = F.interpolate(labels[:, None].float(), size=out_hw, mode="nearest")[:, 0].long()
    return labels, predict_depth(depth, rgb, out_hw, horizons, camera_heights)


@torch.no_grad()
def predict_depth(depth: TinyUNet, rgb: torch.Tensor, out_hw: tuple[int, int], horizons: Sequence[float],
                  camera_heights: Sequence[float]) -> torch.Tensor:
    """Depth in metres (N, H, W) at `out_hw` for uint8 RGB (N, h, w, 3)."""
    x = normalise(rgb)
    if x.shape[-2:] != (INPUT_SIDE, INPUT_SIDE):
        x = F.interpolate(x, size=(INPUT_SIDE, INPUT_SIDE), mode="area")
    prior = ray_prior(horizons, camera_heights)
    log_depth = log_depth_of(depth(depth_input(x, prior)), prior)[:, None]
    log_depth = F.interpolate(log_depth, size=out_hw, mode="bilinear", align_corners=False)[:, 0]
    return log_depth.exp().clamp(MIN_DEPTH, MAX_DEPTH)
