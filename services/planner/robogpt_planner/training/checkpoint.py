"""What both training loops (the decoder's and the slot readers') share: one optimiser step, the
smoothed loss, and the resumable checkpoint (model, optimiser, step, torch RNG)."""

from __future__ import annotations

import math
from pathlib import Path

import torch


def optimise(loss: torch.Tensor, module: torch.nn.Module, opt: torch.optim.Optimizer, clip: float = 1.0) -> float:
    """Back-propagate `loss`, clip the gradient norm, step; the loss's value."""
    opt.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(module.parameters(), clip)
    opt.step()
    return loss.item()


def smoothed(average: float, value: float) -> float:
    return value if math.isnan(average) else 0.98 * average + 0.02 * value


def save(path: Path, module: torch.nn.Module, opt: torch.optim.Optimizer, step: int) -> None:
    torch.save({"model": module.state_dict(), "opt": opt.state_dict(), "step": step,
                "torch_rng": torch.get_rng_state()}, path)


def resume(path: Path, module: torch.nn.Module, opt: torch.optim.Optimizer) -> int:
    """Restore a checkpoint written by `save`; the step it was written at."""
    state = torch.load(path, weights_only=False)
    module.load_state_dict(state["model"])
    opt.load_state_dict(state["opt"])
    torch.set_rng_state(state["torch_rng"])
    return state["step"]
