"""`robogpt eval episodes`: the paper's Table I (SR, PLWSR, GC, PLWGC, HLP ACC per ablation), per task type.

Items: ALFRED traj_data.json files (a file, a folder, a `.tar.zst`, a shipped `.jsonl.zst`), a
shipped split (`valid_seen`, `unseen_dev`, `unseen_test`), or a `.jsonl` episode set whose lines are
`{"trajectory", "instruction"}` or `{"procedural": spec, "instruction"}`
(data/orchestrator/name_mismatch.jsonl). As in ALFRED, every (trajectory, annotation) pair of an
ALFRED trajectory is one episode (`annotations="all"`; "first" keeps annotation 0); `sample` takes an
even share of trajectories across task types. Each item runs the in-process loop (simulator,
perception, planner and Re-Plan built in the worker process) under each ablation; `--workers N` runs
N processes. The episode limits (`--max-steps`, `--max-failures`) and the seed are the same for
every ablation and recorded in each row's options. Results are appended to `results.jsonl` in the
output folder as they finish, so a second run skips what is done (resumable; a rerun under other
settings is refused: `check_rows`). An item that is refused or crashes is scored as an agent that
did nothing (`null_metrics`); report.py makes the tables. With `videos` (robogpt_cli.video.EvalVideos)
each finished row that asks for one is replayed into `videos/<key>__<ablation>.mp4`.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from itertools import zip_longest
from pathlib import Path
from typing import Any

from robogpt_orchestrator.agent.episode import Progress
from robogpt_orchestrator.report import read_rows, tables
from robogpt_orchestrator.results import pack_step
from robogpt_orchestrator.runner import run_resolved
from robogpt_orchestrator.tasks import ResolvedTask, from_traj_data, resolve_task
from robogpt_shared import alfred
from robogpt_shared.contracts.episode import (
    REFERENCE_PLANNER,
    AlfredTask,
    EpisodeMetrics,
    EpisodeOptions,
    ProceduralTask,
    StepRecord,
)
from robogpt_shared.kit.errors import ServiceError


# The paper's full system: RoboPlanner, Re-Plan and RoboSkill's learned perception. Every other
# ablation is named by what it changes, joined with "+" ("gt-perception+no-replan"), always in the
# order below, so one setting has one name.
FULL: dict[str, Any] = {"planner_backend": "robo", "replan": True, "perception_backend": "learned"}
FULL_TEXT = ("RoboGPT as the paper means it: the robo planner, Re-Plan on, perception's learned segmentation "
             "and depth nets (no simulator sightings)")
CHANGES: dict[str, tuple[dict[str, Any], str]] = {
    "gt-perception": ({"perception_backend": "gt"},
                      "ground-truth perception: the simulator's segmentation and depth, and its visible objects "
                      "as sightings"),
    "no-roboplanner": ({"planner_backend": "template"},
                       "the template planner (TF-IDF + SVM slots) in place of the robo planner"),
    "no-replan": ({"replan": False}, "Re-Plan off: a target that is not found is not substituted"),
    "reference-plans": ({"planner_backend": REFERENCE_PLANNER},
                        "each ALFRED task's reference plan in place of a planner (the agent alone)"),
}


class UnknownAblation(ValueError):
    pass


def _changes(name: str) -> list[str]:
    if name.strip() == "full":
        return []
    parts = [p.strip() for p in name.split("+")]
    unknown = [p for p in parts if p not in CHANGES]
    if unknown or not parts:
        raise UnknownAblation(f"unknown ablation part(s) {unknown or [name]}; an ablation is full or a '+' "
                              f"of {list(CHANGES)}")
    touched = [k for p in parts for k in CHANGES[p][0]]
    if len(touched) != len(set(touched)) or len(set(parts)) != len(parts):
        raise UnknownAblation(f"ablation {name!r} changes one setting twice")
    return sorted(parts, key=list(CHANGES).index)


def canonical(name: str) -> str:
    """The one name of an ablation: `full`, or its changes in CHANGES order ("no-replan+gt-perception"
    is "gt-perception+no-replan"). Raises UnknownAblation."""
    return "+".join(_changes(name)) or "full"


def ablation_options(name: str) -> dict[str, Any]:
    """The episode options of an ablation: FULL with its changes."""
    out = dict(FULL)
    for part in _changes(name):
        out |= CHANGES[part][0]
    return out


def legend(names: list[str]) -> dict[str, str]:
    """What each ablation is, as the table prints it; `full` first, which the others are read against."""
    out = {"full": FULL_TEXT}
    for name in map(canonical, names):
        parts = _changes(name)
        out[name] = "as full, with " + "; and ".join(CHANGES[p][1] for p in parts) if parts else FULL_TEXT
    return out


def setting(*, split: str | None, paths: list[str], with_steps: bool, annotations: str, ablations: list[str],
            limits: dict[str, int] | None = None) -> dict[str, str]:
    """What a table was measured in: simulator, perception and planner per ablation, instructions,
    annotations, the episode limits and seed (`run_limits`), the items, and the commit."""
    import subprocess

    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=Path(__file__).parent,
                                capture_output=True, text=True, timeout=5).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    return {"simulator": "built-in (box renderer, ALFRED rules)",
            "perception": ", ".join(f"{a}: {ablation_options(a)['perception_backend']}" for a in ablations),
            "planner": ", ".join(f"{a}: {ablation_options(a)['planner_backend']}" for a in ablations),
            "instructions": "goal + step-by-step" if with_steps else "goal only",
            "annotations": "all per trajectory" if annotations == "all" else "the first per trajectory",
            **({"limits": ", ".join(f"{k} {v}" for k, v in limits.items())} if limits else {}),
            "items": split or ", ".join(paths), "commit": commit}


LIMIT_KEYS = ("max_steps", "max_failures", "seed")


def run_limits(max_steps: int | None = None, max_failures: int | None = None, seed: int | None = None
               ) -> dict[str, int]:
    """The episode limits and seed of a run (every ablation's), EpisodeOptions' defaults where not given."""
    given = {"max_steps": max_steps, "max_failures": max_failures, "seed": seed}
    out = {k: EpisodeOptions.model_fields[k].default if given[k] is None else given[k] for k in LIMIT_KEYS}
    EpisodeOptions(**out)  # in range, or ValidationError
    return out


@dataclass
class Item:
    key: str
    task: AlfredTask | ProceduralTask | None  # None: `traj` is an ALFRED traj_data read from a file
    instruction: str | None
    steps: list[str] | None = None  # step-by-step instructions, with --with-steps
    task_type: str | None = None  # ALFRED's, for the per-type table
    trajectory: str | None = None  # what `sample` keeps or drops as a whole (all its annotations)
    task_id: str | None = None  # ALFRED's (trial_T...) and the annotation index: the leaderboard's episode
    repeat_idx: int | None = None
    traj: dict[str, Any] | None = None

    def resolve(self, options: EpisodeOptions) -> ResolvedTask:
        if self.traj is not None:
            return from_traj_data(self.traj, options)
        return resolve_task(self.task, [], options)


def _alfred_items(key: str, traj: dict[str, Any], instruction: str | None = None, *, with_steps: bool = False,
                  trajectory_id: str | None = None, annotations: str = "all") -> Iterator[Item]:
    """The trajectory's episodes: one per annotation (key `<id>/ann_<k>`), or one with a given instruction.
    A shipped trajectory is run by its id; any other by its content."""
    task = AlfredTask(trajectory=trajectory_id) if trajectory_id else None
    held = None if trajectory_id else traj
    kind = traj.get("task_type")
    task_id = traj.get("task_id")
    if instruction is not None:
        yield Item(key, task, instruction, alfred.step_instructions(traj) if with_steps else None, kind, key,
                   task_id, 0, held)
        return
    for k in alfred.annotation_indices(traj, annotations):
        yield Item(f"{key}/ann_{k}", task, alfred.annotation(traj, k),
                   alfred.step_instructions(traj, k) if with_steps else None, kind, key, task_id, k, held)


def load_items(paths: list[str], split: str | None = None, *, with_steps: bool = False,
               annotations: str = "all") -> Iterator[Item]:
    """Evaluation items; `with_steps` adds each ALFRED annotation's step-by-step instructions."""
    if split:
        for tid, row in sorted(alfred.load_split(split).items()):
            yield from _alfred_items(tid, row, with_steps=with_steps, trajectory_id=tid, annotations=annotations)
    for raw in paths:
        path = Path(raw)
        if path.suffix == ".jsonl":
            for n, line in enumerate(path.read_text().splitlines()):
                if not line.strip():
                    continue
                row = json.loads(line)
                if row.get("procedural"):
                    yield Item(row.get("id", f"{path.name}:{n}"), ProceduralTask(spec=row["procedural"]),
                               row["instruction"])
                else:
                    traj = alfred.find_trajectory(row["trajectory"])
                    yield from _alfred_items(row.get("id", row["trajectory"]), traj, row.get("instruction"),
                                             with_steps=with_steps, trajectory_id=row["trajectory"])
            continue
        for name, traj in alfred.iter_traj_files(path):
            if isinstance(traj, dict):
                yield from _alfred_items(str(traj.get("id") or name), traj, with_steps=with_steps,
                                         annotations=annotations)


def sample(items: list[Item], *, every: int = 1, limit: int | None = None) -> list[Item]:
    """An even share of the trajectories across task types, each with all its items: every `every`-th
    trajectory of each task type, then (with `limit`) trajectories taken a task type at a time in turn
    until `limit` items are reached. Order within a type is the items' (sorted) order."""
    of: dict[str, list[Item]] = {}
    for it in items:
        of.setdefault(it.trajectory or it.key, []).append(it)
    by_type: dict[str | None, list[str]] = {}
    for traj, mine in of.items():
        by_type.setdefault(mine[0].task_type, []).append(traj)
    turns = zip_longest(*(trajs[::every] for trajs in by_type.values()))
    out = [it for turn in turns for traj in turn if traj is not None for it in of[traj]]
    return out[:limit] if limit is not None else out


# ---- one process's side ----------------------------------------------------------------------------
_LOOP: asyncio.AbstractEventLoop | None = None
_FACTORY = None


def _init(redis_url: str) -> None:
    global _LOOP, _FACTORY
    import torch

    torch.set_num_threads(1)
    from robogpt_cli.inprocess import InProcessFactory

    _LOOP = asyncio.new_event_loop()
    _FACTORY = InProcessFactory(redis_url)


def run_item(item: Item, ablation: str, limits: dict[str, int] | None = None) -> dict[str, Any]:
    return _LOOP.run_until_complete(_run(item, ablation, limits))


async def _run(item: Item, ablation: str, limits: dict[str, int] | None = None) -> dict[str, Any]:
    options = EpisodeOptions(**ablation_options(ablation), **run_limits(**(limits or {})))
    instruction, steps_given = item.instruction or "", item.steps or []
    row: dict[str, Any] = {"key": item.key, "ablation": ablation, "instruction": instruction,
                           "step_instructions": steps_given, "options": options.model_dump(mode="json")}
    steps: list[list[Any]] = []

    async def record(step: StepRecord) -> None:
        steps.append(pack_step(step))

    row |= {"task_type": item.task_type, "task_id": item.task_id, "repeat_idx": item.repeat_idx}
    downstream = None
    try:
        downstream = await _FACTORY.bundle(options.perception_backend)
        result = await run_resolved(downstream, item.resolve(options), instruction, steps_given, options,
                                    map_id=f"eval-{abs(hash((item.key, ablation)))}", progress=Progress(on_step=record))
        row |= {"metrics": result.metrics.model_dump(mode="json"), "status": result.status.value,
                "failure": result.failure and result.failure.code,
                "replans": len(result.outcome.replans) if result.outcome else 0,
                "plan": [p.text for p in result.plan],
                "replan_records": [r.model_dump(mode="json") for r in result.outcome.replans] if result.outcome else []}
    except Exception as exc:  # noqa: BLE001 - one bad item is a failed episode, not a failed evaluation
        code = getattr(exc, "code", None)
        null = await null_metrics(downstream, item, options) if downstream is not None else None
        row |= {"metrics": null and null.model_dump(mode="json"), "status": "failed", "not_run": True,
                "failure": code or f"{type(exc).__name__}: {str(exc)[:200]}"}
    row["steps"] = steps
    return row


async def null_metrics(downstream, item: Item, options: EpisodeOptions | None = None) -> EpisodeMetrics | None:
    """What ALFRED scores for an agent that stops at once: the task reset, its goal conditions as they
    stand at the start (their real total), the expert's length, 0 steps, the plan wrong. None when the
    task itself cannot be reset (there is no goal to count)."""
    try:
        task = item.resolve(options or EpisodeOptions())  # the run's seed: the same scene
        reset = await downstream.simulator.reset(task.reset)
        try:
            goal = (await downstream.simulator.goal(reset.episode_id)).status
        finally:
            await downstream.simulator.close_episode(reset.episode_id)
    except (ServiceError, ValueError):
        return None
    return EpisodeMetrics(success=goal.success, goal_conditions_met=goal.satisfied_conditions,
                          goal_conditions_total=goal.total_conditions, steps=0,
                          expert_steps=reset.expert_path_length,
                          hlp_correct=False if task.reference is not None else None)


def replay_task(item: Item, out: Path) -> dict[str, Any]:
    """The task as a replay names it: an uploaded traj_data is written once to `tasks/` in the output
    folder and named by its path relative to that folder."""
    if item.traj is None:
        return item.task.model_dump(mode="json")
    name = f"tasks/{hashlib.sha1(item.key.encode()).hexdigest()[:16]}.json"
    path = out / name
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(item.traj))
    return {"kind": "alfred", "file": name}


# ---- the driver ------------------------------------------------------------------------------------
class StaleResults(ValueError):
    """results.jsonl holds episodes of an ablation name run under another definition of it."""


SETTING_KEYS = tuple(FULL)


def check_rows(rows: list[dict[str, Any]], names: list[str], limits: dict[str, int] | None = None) -> None:
    """Refuses rows of `names` whose recorded options are not the ablation's options today (a folder
    from before a definition changed), or ran under other episode limits or another seed than
    `limits` (`run_limits`; EpisodeOptions' defaults when None): resuming or tabling them would mix
    two settings under one name. A row that records no limit ran under the default."""
    limits = run_limits(**(limits or {}))
    want = {name: {**{k: ablation_options(name)[k] for k in SETTING_KEYS}, **limits} for name in names}
    defaults = run_limits()
    for r in rows:
        if r["ablation"] not in want or r.get("options") is None:
            continue
        got = {**{k: r["options"].get(k) for k in SETTING_KEYS},
               **{k: r["options"].get(k, defaults[k]) for k in LIMIT_KEYS}}
        if got != want[r["ablation"]]:
            changed = {k: v for k, v in want[r["ablation"]].items() if got[k] != v}
            raise StaleResults(f"{r['key']!r} under {r['ablation']!r} ran with {got}, but this run asks for "
                               f"{changed}: use another --out (or the settings it ran with)")


def done_keys(rows: list[dict[str, Any]]) -> set[tuple[str, str]]:
    return {(r["ablation"], r["key"]) for r in rows}


def run_all(items: list[Item], ablations: list[str], out: Path, *, workers: int, redis_url: str,
            progress=None, limits: dict[str, int] | None = None, videos=None) -> None:
    """Runs what results.jsonl does not hold yet. `progress(n, total, row)`: after each row (row None
    at the start). `videos` (an EvalVideos): each new row's video, then those of the rows already
    done that lack one."""
    out.mkdir(parents=True, exist_ok=True)
    results = out / "results.jsonl"
    runs = list(dict.fromkeys(canonical(ab) for ab in ablations))
    limits = run_limits(**(limits or {}))
    rows = read_rows(results)
    check_rows(rows, runs, limits)
    done = done_keys(rows)
    todo = [(it, ab) for ab in runs for it in items if (ab, it.key) not in done]
    if progress is not None:
        progress(0, len(todo), None)
    if todo:
        with ProcessPoolExecutor(max_workers=workers, initializer=_init, initargs=(redis_url,)) as pool, \
                results.open("a") as fh:
            futures = {pool.submit(run_item, it, ab, limits): it for it, ab in todo}
            for n, f in enumerate(as_completed(futures), 1):
                row = {**f.result(), "task": replay_task(futures[f], out)}
                fh.write(json.dumps(row) + "\n")
                fh.flush()
                if videos is not None:
                    videos.add(row)
                if progress is not None:
                    progress(n, len(todo), row)
    if videos is not None:
        wanted = {(ab, it.key) for ab in runs for it in items}
        for row in rows:
            if (row.get("ablation"), row.get("key")) in wanted:
                videos.add(row)


class RunningSR:
    """The success rate over the rows finished so far, per ablation (the progress bar's column)."""

    def __init__(self) -> None:
        self.counts: dict[str, list[int]] = {}

    def add(self, row: dict[str, Any]) -> None:
        n = self.counts.setdefault(str(row.get("ablation")), [0, 0])
        n[0] += bool((row.get("metrics") or {}).get("success"))
        n[1] += 1

    def text(self) -> str:
        if not self.counts:
            return "SR -"
        parts = [(ab, ok, n) for ab, (ok, n) in self.counts.items()]
        if len(parts) == 1:
            _, ok, n = parts[0]
            return f"SR {100 * ok / n:.1f}% ({ok}/{n})"
        return "SR " + " · ".join(f"{ab} {100 * ok / n:.0f}% ({ok}/{n})" for ab, ok, n in parts)


def perception_pairs(ablations: list[str]) -> list[tuple[str, str]]:
    """(gt, learned) pairs among the ablations that differ in their perception backend alone, gt
    perception in the first: what perception_cost compares."""
    names = list(dict.fromkeys(map(canonical, ablations)))
    opts = {n: ablation_options(n) for n in names}

    def rest(n: str) -> dict[str, Any]:
        return {k: v for k, v in opts[n].items() if k != "perception_backend"}

    return [(g, m) for g in names for m in names
            if opts[g]["perception_backend"] == "gt" != opts[m]["perception_backend"] and rest(g) == rest(m)]


def table(results: Path, ablations: list[str], keys: set[str] | None = None,
          limits: dict[str, int] | None = None) -> dict[str, dict[str, Any]]:
    """The tables over results.jsonl (report.tables), one per ablation under its one name."""
    names = list(dict.fromkeys(map(canonical, ablations)))
    rows = read_rows(results)
    check_rows(rows, names, limits)
    return tables(rows, names, keys)
