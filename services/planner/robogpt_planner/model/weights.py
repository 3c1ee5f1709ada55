"""Weights on disk: `planner.safetensors` (the network, float32) + `planner.json` (its config,
the type vocabulary it was trained with, and how it was trained); optionally the slot readers
(`reader_goal.safetensors`, `reader_steps.safetensors`, float16) + `readers.json` (their configs,
fusion weights and training records)."""

from __future__ import annotations

import json
from pathlib import Path

from robogpt_planner.model.fusion import Fusion
from robogpt_planner.model.network import NetConfig, PlannerNet
from robogpt_planner.model.program import SLOTS, vocab
from robogpt_planner.model.reader import ReaderConfig, SlotReader
from safetensors.torch import load_file, save_file

WEIGHTS = "planner.safetensors"
CONFIG = "planner.json"
READERS = "readers.json"
READER_KINDS = ("goal", "steps")  # goal-only inputs, goal + step-by-step inputs
DEFAULT_DIR = Path(__file__).resolve().parent.parent / "weights"


class WeightsError(RuntimeError):
    """The weights are missing or do not fit this code (another vocabulary, another slot set)."""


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


def reader_file(kind: str) -> str:
    return f"reader_{kind}.safetensors"


def save_readers(readers: dict[str, tuple[SlotReader, dict]], fusion: dict[str, Fusion], out: str | Path) -> None:
    """Write each reader (float16: half the size, the same readings) and the fusion weights of each
    input kind (a kind may have fusion weights and no reader: then the prior is the template's)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for kind in (*readers, *fusion):
        if kind not in READER_KINDS:
            raise ValueError(f"unknown reader kind {kind!r}; known: {READER_KINDS}")
    meta = {"types": list(vocab().types), "readers": {}, "fusion": {k: f.as_dict() for k, f in fusion.items()}}
    for kind, (reader, info) in readers.items():
        tensors = {k: (v.half() if v.is_floating_point() else v).detach().contiguous().clone()
                   for k, v in reader.state_dict().items()}
        save_file(tensors, str(out / reader_file(kind)))
        meta["readers"][kind] = {"cfg": reader.cfg.as_dict(), **info}
    (out / READERS).write_text(json.dumps(meta, indent=1) + "\n")


def load_readers(folder: str | Path = DEFAULT_DIR) -> tuple[dict[str, SlotReader], dict[str, Fusion]]:
    """The readers in `folder` (kind -> reader in eval mode) and the fusion weights of each kind;
    ({}, {}) when it has none."""
    folder = Path(folder)
    if not (folder / READERS).exists():
        return {}, {}
    meta = json.loads((folder / READERS).read_text())
    if meta.get("types") != list(vocab().types):
        raise WeightsError(f"the readers in {folder} were trained with another type vocabulary")
    readers = {}
    for kind, entry in meta["readers"].items():
        path = folder / reader_file(kind)
        if not path.exists():
            raise WeightsError(f"{READERS} names a {kind} reader but {path.name} is missing")
        reader = SlotReader(ReaderConfig(**entry["cfg"]))
        reader.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in load_file(str(path)).items()})
        reader.eval()
        readers[kind] = reader
    return readers, {k: Fusion(**f) for k, f in meta.get("fusion", {}).items()}
