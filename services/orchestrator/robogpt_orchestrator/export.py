"""ALFRED's leaderboard JSON from an evaluation's results.jsonl (askforalfred/alfred models/eval/leaderboard.py).

The leaderboard takes, per test split, a list with one entry per episode, `{task_id: [api_action, ...]}`:
the AI2-THOR actions the agent sent, in order, as ALFRED's `ThorEnv.va_interact` writes them
(`{"action": "MoveAhead", "forceAction": true}`, `{"action": "PickupObject", "objectId": ...}`,
`{"action": "PutObject", "objectId": <held>, "receptacleObjectId": ..., "forceAction": true,
"placeStationary": true}`, ...). Failed actions are kept (the leaderboard replays them and counts the
failures as ALFRED's evaluation does). Episodes are ordered by (task_id, repeat_idx).
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

SPLITS = ("tests_seen", "tests_unseen")
NAVIGATION = frozenset({"MoveAhead", "RotateLeft", "RotateRight", "LookUp", "LookDown"})
INTERACTION = frozenset({"PickupObject", "PutObject", "OpenObject", "CloseObject", "ToggleObjectOn",
                         "ToggleObjectOff", "SliceObject"})
_TRIAL = re.compile(r"^trial_T\d{8}_\d{6}_\d+$")
_ANN = re.compile(r"^ann_(\d+)$")


class ExportError(ValueError):
    """A results row that cannot be written as a leaderboard entry."""


def episode_id(row: dict[str, Any]) -> tuple[str, int]:
    """(ALFRED task_id, repeat_idx) of a results row: recorded by the run, else read from its key
    (`<split>/<task_folder>/trial_T.../ann_<k>`; a key without an annotation is annotation 0)."""
    if row.get("task_id"):
        return str(row["task_id"]), int(row.get("repeat_idx") or 0)
    parts = str(row.get("key", "")).split("/")
    trial = next((p for p in parts if _TRIAL.match(p)), None)
    if trial is None:
        raise ExportError(f"row {row.get('key')!r} is not an ALFRED trajectory (no trial_T... task id)")
    ann = next((int(m.group(1)) for p in parts if (m := _ANN.match(p))), 0)
    return trial, ann


def api_actions(steps: list[list[Any]]) -> list[dict[str, Any]]:
    """The packed step records of a row (results.pack_step) as ALFRED api_action dicts."""
    out: list[dict[str, Any]] = []
    held: str | None = None
    for step in steps:
        action, object_id, success = step[0], step[1], step[2]
        if action in NAVIGATION:
            out.append({"action": action, "forceAction": True})
        elif action == "PutObject":
            out.append({"action": action, "objectId": held, "receptacleObjectId": object_id,
                        "forceAction": True, "placeStationary": True})
            if success:
                held = None
        elif action in INTERACTION:
            api = {"action": action, "objectId": object_id}
            if action == "OpenObject":
                api["moveMagnitude"] = 1.0
            out.append(api)
            if action == "PickupObject" and success:
                held = object_id
        else:
            raise ExportError(f"action {action!r} has no ALFRED api form")
    return out


def leaderboard(rows: list[dict[str, Any]], split: str, ablation: str) -> dict[str, list[dict[str, list]]]:
    """`{"tests_seen": [...], "tests_unseen": [...]}` with `ablation`'s episodes under `split`."""
    if split not in SPLITS:
        raise ExportError(f"the leaderboard's splits are {', '.join(SPLITS)}, not {split!r}")
    mine = [r for r in rows if r.get("ablation") == ablation]
    if not mine:
        raise ExportError(f"no episodes of ablation {ablation!r} in the results")
    entries = sorted(((episode_id(r), api_actions(r.get("steps") or [])) for r in mine), key=lambda e: e[0])
    out: dict[str, list[dict[str, list]]] = {s: [] for s in SPLITS}
    out[split] = [{task_id: actions} for (task_id, _), actions in entries]
    return out


def check(doc: Any) -> None:
    """ALFRED's leaderboard format: both splits, each a list of one-key {task_id: [api_action]} dicts."""
    if not isinstance(doc, dict) or set(doc) != set(SPLITS):
        raise ExportError(f"top-level keys must be {SPLITS}")
    for split in SPLITS:
        if not isinstance(doc[split], list):
            raise ExportError(f"{split} must be a list")
        for entry in doc[split]:
            if not isinstance(entry, dict) or len(entry) != 1:
                raise ExportError(f"{split}: each entry is one {{task_id: actions}}")
            (task_id, actions), = entry.items()
            if not _TRIAL.match(task_id) or not isinstance(actions, list):
                raise ExportError(f"{split}: bad entry for {task_id!r}")
            for api in actions:
                if not isinstance(api, dict) or api.get("action") not in NAVIGATION | INTERACTION:
                    raise ExportError(f"{split}/{task_id}: bad action {api!r}")
                if api["action"] in INTERACTION and not isinstance(api.get("objectId"), str | None):
                    raise ExportError(f"{split}/{task_id}: {api['action']} without an objectId")


def write(results: Path, out: Path, split: str, ablation: str) -> int:
    from robogpt_orchestrator.report import read_rows

    doc = leaderboard(read_rows(results), split, ablation)
    check(doc)
    out.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    return len(doc[split])
