"""Weights on disk: `planner.safetensors` (the network, float32) + `planner.json` (its config,
the type vocabulary it was trained with, and how it was trained)."""

from __future__ import annotations

import json
from pathlib import Path

from robogpt_planner.dataset.names import names
from robogpt_planner.model.network import NetConfig, PlannerNet
from robogpt_planner.model.program import SLOTS, vocab
from safetensors.torch import load_file, save_file

WEIGHTS = "planner.safetensors"
CONFIG = "planner.json"
DEFAULT_DIR = Path(__file__).resolve().parent.parent / "weights"


class WeightsError(RuntimeError):
    """The weights are missing or do not fit this code (another vocabulary, another slot set)."""


def type_phrases() -> list[str]:
    """What each type is called, for the name embeddings of the type table ("key chain")."""
    return [names(t)[0] if names(t) else t for t in vocab().types]


def save_weights(net: PlannerNet, out: str | Path, info: dict) -> None:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().contiguous().clone() for k, v in net.state_dict().items()}
    save_file(tensors, str(out / WEIGHTS))
    meta = {"net": net.cfg.as_dict(), "slots": list(SLOTS), **info}
    (out / CONFIG).write_text(json.dumps(meta, indent=1) + "\n")


def load_weights(folder: str | Path = DEFAULT_DIR) -> tuple[PlannerNet, dict]:
    folder = Path(folder)
    wpath, cpath = folder / WEIGHTS, folder / CONFIG
    if not wpath.exists() or not cpath.exists():
        raise WeightsError(f"no planner weights in {folder} (run `robogpt train planner`)")
    meta = json.loads(cpath.read_text())
    if meta.get("types") != list(vocab().types) or meta.get("slots") != list(SLOTS):
        raise WeightsError(f"the weights in {folder} were trained with another type vocabulary or slot set")
    tensors = load_file(str(wpath))
    net = PlannerNet(NetConfig(**meta["net"]), tensors["type_names"])
    net.load_state_dict(tensors)
    net.eval()
    return net, meta
