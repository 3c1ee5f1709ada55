"""What the viewer replays: an episode of the store, or one line of an evaluation's results.jsonl.

Evaluations are found only under the configured `eval_dirs`: each folder there, and each folder
directly inside one, that holds a `results.jsonl` (the `--out` folder of `robogpt eval episodes`).
A request names an evaluation by its folder name and is answered from that lookup table; no path
from a request is ever joined to a folder.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from robogpt_shared.contracts.episode import (
    EpisodeMetrics,
    EpisodeState,
    EpisodeStatus,
    ReplanRecord,
    StepRecord,
    TaskSpec,
)
from robogpt_shared.contracts.viewer import (
    EvaluationEpisode,
    EvaluationNotFound,
    EvaluationResponse,
    EvaluationSummary,
    ReplayEpisode,
)
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator.results import unpack_step
from robogpt_orchestrator.tasks import parse_task

NAME = re.compile(r"^[A-Za-z0-9._-]{1,128}$")
MAX_RESULTS_BYTES = 256 * 1024 * 1024


@dataclass
class EpisodeSource:
    """A stored episode; its step records are read from Redis as the replay needs them."""

    store: EpisodeStore
    state: EpisodeState
    data_dirs: list[Path]

    @property
    def key(self) -> str:
        return f"episode:{self.state.episode_id}:{self.state.attempt}"

    @property
    def task(self) -> TaskSpec:
        return self.state.task

    @property
    def seed(self) -> int:
        return self.state.options.seed

    async def count(self) -> int:
        return await self.store.count_steps(self.state.episode_id)

    async def records(self, start: int, stop: int) -> list[StepRecord]:
        if stop <= start:
            return []
        return await self.store.steps(self.state.episode_id, start, stop - 1)

    def episode(self) -> ReplayEpisode:
        s = self.state
        return ReplayEpisode(source="episode", episode_id=s.episode_id, status=s.status, instruction=s.instruction,
                             task=s.task.model_dump(mode="json"), options=s.options.model_dump(mode="json"),
                             plan=[p.text for p in s.plan], step_index=s.step_index,
                             steps_taken=s.steps_taken, failed_actions=s.failed_actions, replans=s.replans,
                             metrics=s.metrics, failure=s.failure, live=not s.status.finished)


class _Loose(BaseModel):
    model_config = ConfigDict(extra="allow")


class _LineTask(_Loose):
    kind: str = "alfred"
    file: str | None = None
    trajectory: str | None = None


class _LineOptions(_Loose):
    seed: int = 0


class ResultLine(_Loose):
    """The fields of a results.jsonl line the viewer reads, with their types. A line that does not
    validate (hand-edited, truncated, from another tool) is shown as unreadable, never as a 500."""

    key: str
    ablation: str
    status: str | None = None
    failure: str | None = None
    instruction: str | None = None
    metrics: EpisodeMetrics | None = None
    replans: int = Field(0, ge=0)
    options: _LineOptions = Field(default_factory=_LineOptions)
    task: _LineTask | None = None
    steps: list[list[Any]] | None = None
    plan: list[str] = Field(default_factory=list)
    replan_records: list[ReplanRecord] = Field(default_factory=list)


def read_line(line: str) -> dict[str, Any]:
    """The line as a dict when it is a readable result; {} otherwise."""
    try:
        row = json.loads(line) if line.strip() else None
        ResultLine.model_validate(row)
    except (ValueError, ValidationError):
        return {}
    return row


@dataclass
class EvaluationRow:
    """One line of results.jsonl; replayable when it carries its task and steps."""

    folder: Path
    name: str
    index: int
    row: dict[str, Any]
    version: float  # the file's mtime: a rerun that rewrites the file opens new replays

    @property
    def key(self) -> str:
        return f"eval:{self.name}:{self.index}:{self.version}"

    @property
    def replayable(self) -> bool:
        return isinstance(self.row.get("task"), dict) and isinstance(self.row.get("steps"), list)

    @property
    def task(self) -> TaskSpec:
        task = dict(self.row.get("task") or {})
        if task.get("file"):
            task["file"] = str(self.folder / task["file"])  # relative to the evaluation folder
        return parse_task(task)

    @property
    def data_dirs(self) -> list[Path]:
        return [self.folder]

    @property
    def seed(self) -> int:
        return int((self.row.get("options") or {}).get("seed", 0))

    def _unpack(self, start: int, stop: int | None) -> list[StepRecord]:
        try:
            return [unpack_step(i, s) for i, s in enumerate((self.row.get("steps") or [])[start:stop], start)]
        except (TypeError, ValueError) as exc:
            raise EvaluationNotFound(f"line {self.index} of {self.name}/results.jsonl has unreadable steps") from exc

    def _steps(self) -> list[StepRecord]:
        return self._unpack(0, None)

    async def count(self) -> int:
        return len(self.row.get("steps") or [])

    async def records(self, start: int, stop: int) -> list[StepRecord]:
        return self._unpack(start, stop)

    def metrics(self) -> EpisodeMetrics | None:
        m = self.row.get("metrics")
        return EpisodeMetrics.model_validate(m) if m else None

    def episode(self) -> ReplayEpisode:
        r = self.row
        steps = self._steps()
        status = EpisodeStatus(r["status"]) if r.get("status") in EpisodeStatus._value2member_map_ else EpisodeStatus.FAILED
        failure = None
        if r.get("failure"):
            from robogpt_shared.contracts.episode import EpisodeFailure

            failure = EpisodeFailure(code=str(r["failure"])[:200], message=str(r["failure"]))
        return ReplayEpisode(
            source="evaluation", episode_id=f"{self.name}/{self.index}", status=status,
            instruction=r.get("instruction") or "", task=r.get("task") or {}, options=r.get("options") or {},
            plan=list(r.get("plan") or []), step_index=max((s.plan_step or 0 for s in steps), default=0),
            steps_taken=len(steps), failed_actions=sum(not s.success for s in steps),
            replans=[ReplanRecord.model_validate(x) for x in r.get("replan_records") or []],
            metrics=self.metrics(), failure=failure, live=False)


class Evaluations:
    def __init__(self, roots: list[Path]) -> None:
        self.roots = [Path(r).expanduser().resolve() for r in roots]

    def folders(self) -> dict[str, Path]:
        found: dict[str, Path] = {}
        for root in self.roots:
            if not root.is_dir():
                continue
            candidates = [root, *sorted(p for p in root.iterdir() if p.is_dir())]
            for folder in candidates:
                if (folder / "results.jsonl").is_file() and NAME.match(folder.name):
                    found.setdefault(folder.name, folder)
        return found

    def folder(self, name: str) -> Path:
        folder = self.folders().get(name) if NAME.match(name or "") else None
        if folder is None:
            raise EvaluationNotFound(f"no evaluation {name[:128]!r}", detail={"hint": "GET /evaluations lists them"})
        return folder

    def rows(self, name: str) -> list[EvaluationRow]:
        folder = self.folder(name)
        results = folder / "results.jsonl"
        if results.stat().st_size > MAX_RESULTS_BYTES:
            raise EvaluationNotFound("results.jsonl is too large to show", detail={"max_bytes": MAX_RESULTS_BYTES})
        version = results.stat().st_mtime
        text = results.read_bytes().decode("utf-8", errors="replace")
        return [EvaluationRow(folder, name, index, read_line(line), version)
                for index, line in enumerate(text.splitlines())]

    def row(self, name: str, index: int) -> EvaluationRow:
        rows = self.rows(name)
        if not 0 <= index < len(rows) or not rows[index].row:
            raise EvaluationNotFound(f"evaluation {name!r} has no episode {index}")
        return rows[index]

    def table(self, folder: Path) -> dict[str, dict[str, Any]]:
        try:
            table = json.loads((folder / "table.json").read_text())
        except (OSError, ValueError):
            return {}
        return table if isinstance(table, dict) else {}

    def summary(self, name: str) -> EvaluationSummary:
        folder = self.folder(name)
        rows = [r for r in self.rows(name) if r.row]
        return EvaluationSummary(name=name, episodes=len(rows), table=self.table(folder),
                                 ablations=list(dict.fromkeys(str(r.row.get("ablation")) for r in rows)))

    def list(self) -> list[EvaluationSummary]:
        return [self.summary(name) for name in sorted(self.folders())]

    def detail(self, name: str, chart_url: str) -> EvaluationResponse:
        folder = self.folder(name)
        rows = [r for r in self.rows(name) if r.row]
        episodes = [EvaluationEpisode(index=r.index, key=str(r.row.get("key")), ablation=str(r.row.get("ablation")),
                                      status=str(r.row.get("status")), failure=r.row.get("failure") and str(r.row["failure"]),
                                      metrics=r.metrics(), replans=int(r.row.get("replans") or 0),
                                      replayable=r.replayable) for r in rows]
        summary = self.summary(name)
        return EvaluationResponse(**summary.model_dump(),
                                  chart=chart_url if (folder / "table.png").is_file() else None, rows=episodes)
