"""The ALFRED trajectories the project ships (data/alfred_traj/*.jsonl.zst), and traj_data inputs.

Ids are `<split>/<task_folder>/<trial>`, e.g.
`valid_seen/pick_two_obj_and_place-KeyChain-None-Sofa-202/trial_T20190908_102840_789300`.
`iter_traj_files` reads what `robogpt sim replay` accepts: a traj_data.json, a folder of them, a
`.tar.zst` of them, or one of the shipped `.jsonl.zst` files.
"""

from __future__ import annotations

import io
import json
import tarfile
from collections.abc import Iterator
from functools import cache
from pathlib import Path
from typing import Any

import zstandard
from robogpt_shared.contracts.simulator import UnknownTrajectory
from robogpt_shared.paths import data_dir

DEFAULT_DIR = data_dir() / "alfred_traj"
# unseen_dev / unseen_test: every train trajectory of the floor plans that nothing mined from trajectories saw
# (scene.HELD_OUT_FLOOR_PLANS), our stand-in for ALFRED's valid_unseen
SPLITS = {"valid_seen": "valid_seen.jsonl.zst", "unseen_dev": "unseen_dev.jsonl.zst",
          "unseen_test": "unseen_test.jsonl.zst", "train_sample500": "train_sample500.jsonl.zst"}


def _read_jsonl_zst(path: Path) -> list[dict[str, Any]]:
    with path.open("rb") as fh:
        text = io.TextIOWrapper(zstandard.ZstdDecompressor().stream_reader(fh), encoding="utf-8")
        return [json.loads(line) for line in text if line.strip()]


@cache
def load_split(split: str, directory: str = str(DEFAULT_DIR)) -> dict[str, dict[str, Any]]:
    if split not in SPLITS:
        raise UnknownTrajectory(f"unknown split {split!r}", detail={"known": list(SPLITS)})
    path = Path(directory) / SPLITS[split]
    if not path.exists():
        raise UnknownTrajectory(f"trajectory file {path} is not there", detail={"split": split})
    return {row["id"]: row for row in _read_jsonl_zst(path)}


def find_trajectory(traj_id: str, directory: str = str(DEFAULT_DIR)) -> dict[str, Any]:
    for split in SPLITS:
        rows = load_split(split, directory)
        if traj_id in rows:
            return rows[traj_id]
    raise UnknownTrajectory(f"no shipped trajectory {traj_id!r}",
                            detail={"hint": "ids look like valid_seen/<task_folder>/<trial>"})


def iter_traj_files(path: Path) -> Iterator[tuple[str, Any]]:
    """(name, parsed JSON or the exception that parsing raised) for each trajectory under `path`."""
    if path.is_dir():
        for p in sorted(path.rglob("traj_data.json")):
            yield str(p), _parse(p.read_bytes())
    elif path.name.endswith(".jsonl.zst"):
        for row in _read_jsonl_zst(path):
            yield row.get("id", str(path)), row
    elif path.name.endswith((".tar.zst", ".tzst")):
        with path.open("rb") as fh:
            stream = zstandard.ZstdDecompressor().stream_reader(fh)
            with tarfile.open(fileobj=stream, mode="r|") as tar:
                for member in tar:
                    if member.isfile() and member.name.endswith("traj_data.json"):
                        extracted = tar.extractfile(member)
                        yield member.name, _parse(extracted.read() if extracted else b"")
    else:
        yield str(path), _parse(path.read_bytes())


def _parse(raw: bytes) -> Any:
    try:
        return json.loads(raw)
    except (ValueError, UnicodeDecodeError) as exc:
        return exc
