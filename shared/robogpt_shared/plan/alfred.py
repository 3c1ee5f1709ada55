"""ALFRED records → goals and reference plans.

A record is one line of the ALFRED JSONL files (train / valid_seen, see data/alfred/README.md) or of
an evaluation file: it carries the task parameters (`task_type`, `object`, `parent`, `mrecep`,
`sliced`, `toggle`) and a `plan`, either canonical (`[{"action", "object"}]`) or ALFRED's own
`high_pddl` (`[{"high_idx", "action", "args"}]`). The reference plan is the canonical `plan` when
the record has one, else the expansion of the parameters.
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.plan.expand import Goal, PlanError, TaskType, expand


def goal_from_record(record: Mapping[str, Any]) -> Goal:
    """The ALFRED parameters of a record as a `Goal`; PlanError when they are missing or unknown."""
    try:
        task_type = TaskType(record["task_type"])
    except (KeyError, ValueError) as exc:
        raise PlanError(f"record has no valid task_type: {record.get('task_type')!r}") from exc
    if not record.get("object"):
        raise PlanError("record has no object")
    return Goal(
        task_type=task_type,
        object=record["object"],
        parent=record.get("parent") or None,
        mrecep=record.get("mrecep") or None,
        sliced=bool(record.get("sliced")),
        toggle=record.get("toggle") or None,
    ).normalized()


def is_canonical_plan(plan: Any) -> bool:
    """Whether `plan` is a list of `{"action", "object"}` steps (not ALFRED's high_pddl)."""
    return (
        isinstance(plan, list)
        and bool(plan)
        and all(isinstance(s, Mapping) and set(s) == {"action", "object"} for s in plan)
    )


def reference_plan(record: Mapping[str, Any]) -> list[PlanStep]:
    """The canonical reference plan of a record (its canonical `plan`, else the expanded parameters)."""
    plan = record.get("plan")
    if is_canonical_plan(plan):
        return [PlanStep.model_validate(s) for s in plan]
    return expand(goal_from_record(record))


def record_type(record: Mapping[str, Any]) -> str:
    """The group a record is reported under: `task_type`, else `category`, else "unknown"."""
    return str(record.get("task_type") or record.get("category") or "unknown")


def read_jsonl(path: str | Path) -> Iterator[dict[str, Any]]:
    """Records of a JSONL file, plain or zstandard-compressed (`.zst`)."""
    path = Path(path)
    if path.suffix == ".zst":
        import zstandard  # only for compressed files; not a dependency of plain-JSONL readers

        with path.open("rb") as raw:
            reader = zstandard.ZstdDecompressor().stream_reader(raw)
            text = io.TextIOWrapper(reader, encoding="utf-8")
            for line in text:
                if line.strip():
                    yield json.loads(line)
        return
    with path.open(encoding="utf-8") as f:
        for line in f:
            if line.strip():
                yield json.loads(line)
