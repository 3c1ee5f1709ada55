"""`robogpt eval episodes`: the paper's Table I (SR, PLWSR, GC, PLWGC, HLP ACC per ablation).

Items: ALFRED traj_data.json files (a file, a folder, a `.tar.zst`, a shipped `.jsonl.zst`), a
shipped split (`valid_seen`), or a `.jsonl` episode set whose lines are `{"trajectory", "instruction"}`
or `{"procedural": spec, "instruction"}` (data/orchestrator/name_mismatch.jsonl). Each item runs the
in-process loop (simulator, perception, planner and Re-Plan built in the worker process) under
each ablation; `--workers N` runs N processes. Results are appended to `results.jsonl` in the output
folder as they finish, so a second run skips what is done (resumable).
"""

from __future__ import annotations

import asyncio
import hashlib
import json
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robogpt_shared.contracts.episode import EpisodeMetrics, EpisodeState, StepRecord

from robogpt_orchestrator.metrics import aggregate

ABLATIONS: dict[str, dict[str, Any]] = {
    "full": {"planner_backend": "robo", "replan": True, "perception_backend": "gt"},
    "no-roboplanner": {"planner_backend": "template", "replan": True, "perception_backend": "gt"},
    "no-replan": {"planner_backend": "robo", "replan": False, "perception_backend": "gt"},
    "gt-perception": {"planner_backend": "robo", "replan": True, "perception_backend": "gt"},
    "learned-perception": {"planner_backend": "robo", "replan": True, "perception_backend": "learned"},
    # the agent alone: each ALFRED task's reference plan instead of a planner (runner.REFERENCE)
    "reference-plans": {"planner_backend": "reference", "replan": True, "perception_backend": "gt"},
}


@dataclass
class Item:
    key: str
    task: dict[str, Any]
    instruction: str | None
    steps: list[str] | None = None  # step-by-step instructions, with --with-steps


def step_instructions(traj: dict[str, Any], index: int = 0) -> list[str] | None:
    """The annotation's step-by-step instructions (`high_descs`), None when it has none."""
    anns = (traj.get("turk_annotations") or {}).get("anns") or []
    if not anns:
        return None
    steps = [d.strip() for d in anns[min(index, len(anns) - 1)].get("high_descs") or [] if d and d.strip()]
    return steps[:64] or None


def _alfred_item(key: str, traj: dict[str, Any], instruction: str | None = None, *, with_steps: bool = False,
                 task: dict[str, Any] | None = None) -> Item:
    from robogpt_orchestrator.tasks import _annotation

    return Item(key, task or {"kind": "alfred", "traj_data": traj}, instruction or _annotation(traj, 0),
                step_instructions(traj) if with_steps else None)


def load_items(paths: list[str], split: str | None = None, *, with_steps: bool = False) -> Iterator[Item]:
    """Evaluation items; `with_steps` adds each ALFRED annotation's step-by-step instructions."""
    from robogpt_simulator.dataset import find_trajectory, iter_traj_files, load_split

    if split:
        for tid, row in sorted(load_split(split).items()):
            yield _alfred_item(tid, row, with_steps=with_steps, task={"kind": "alfred", "trajectory": tid})
    for raw in paths:
        path = Path(raw)
        if path.suffix == ".jsonl":
            for n, line in enumerate(path.read_text().splitlines()):
                if not line.strip():
                    continue
                row = json.loads(line)
                if row.get("procedural"):
                    yield Item(row.get("id", f"{path.name}:{n}"), {"kind": "procedural", "spec": row["procedural"]},
                               row["instruction"])
                else:
                    traj = find_trajectory(row["trajectory"])
                    yield _alfred_item(row.get("id", row["trajectory"]), traj, row.get("instruction"),
                                       with_steps=with_steps, task={"kind": "alfred", "trajectory": row["trajectory"]})
            continue
        for name, traj in iter_traj_files(path):
            if isinstance(traj, dict):
                yield _alfred_item(str(traj.get("id") or name), traj, with_steps=with_steps)


# ---- one process's side ----------------------------------------------------------------------------
_LOOP: asyncio.AbstractEventLoop | None = None
_FACTORY = None


def _init(redis_url: str) -> None:
    global _LOOP, _FACTORY
    import torch

    torch.set_num_threads(1)
    from robogpt_orchestrator.agent.downstream import InProcessFactory

    _LOOP = asyncio.new_event_loop()
    _FACTORY = InProcessFactory(redis_url)


def run_item(item: Item, ablation: str) -> dict[str, Any]:
    return _LOOP.run_until_complete(_run(item, ablation))


def pack_step(record: StepRecord) -> list[Any]:
    """A step record as results.jsonl keeps it (what a replay needs, compactly):
    [action, object_id, success, plan_step, x, z, rotation, horizon, error_message]."""
    p = record.pose
    pose = [round(p.x, 4), round(p.z, 4), round(p.rotation, 3), round(p.horizon, 3)] if p else [None] * 4
    return [record.action, record.object_id, record.success, record.plan_step, *pose,
            None if record.success else record.error_message]


def unpack_step(index: int, packed: list[Any]) -> StepRecord:
    from robogpt_shared.geometry import Pose

    action, object_id, success, plan_step, x, z, rotation, horizon, error = packed
    pose = None if x is None else Pose(x=x, z=z, rotation=rotation, horizon=horizon)
    return StepRecord(index=index, action=action, object_id=object_id, success=success, plan_step=plan_step,
                      pose=pose, error_message=error)


async def _run(item: Item, ablation: str) -> dict[str, Any]:
    from robogpt_orchestrator.agent.episode import Progress
    from robogpt_orchestrator.runner import run_task

    options = {**ABLATIONS[ablation], "max_steps": 1000, "max_failures": 10, "seed": 0}
    state = EpisodeState(episode_id=f"eval-{abs(hash((item.key, ablation)))}", instruction=item.instruction or "",
                         step_instructions=item.steps or [], task=item.task, options=options)
    row: dict[str, Any] = {"key": item.key, "ablation": ablation, "instruction": state.instruction,
                           "step_instructions": state.step_instructions, "options": options}
    steps: list[list[Any]] = []

    async def record(step: StepRecord) -> None:
        steps.append(pack_step(step))

    try:
        downstream = await _FACTORY.bundle(options["perception_backend"])
        result = await run_task(downstream, state, [], Progress(on_step=record))
        row |= {"metrics": result.metrics.model_dump(mode="json"), "status": result.status.value,
                "failure": result.failure and result.failure.code,
                "replans": len(result.outcome.replans) if result.outcome else 0,
                "plan": [p.text for p in result.plan],
                "replan_records": [r.model_dump(mode="json") for r in result.outcome.replans] if result.outcome else []}
    except Exception as exc:  # noqa: BLE001 - one bad item is a failed episode, not a failed evaluation
        row |= {"metrics": None, "status": "failed", "failure": f"{type(exc).__name__}: {str(exc)[:200]}"}
    row["steps"] = steps
    return row


def replay_task(item: Item, out: Path) -> dict[str, Any]:
    """The task as a replay names it: an uploaded traj_data is written once to `tasks/` in the output
    folder and named by its path relative to that folder."""
    if "traj_data" not in item.task:
        return item.task
    name = f"tasks/{hashlib.sha1(item.key.encode()).hexdigest()[:16]}.json"
    path = out / name
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(item.task["traj_data"]))
    return {"kind": "alfred", "file": name}


# ---- the driver ------------------------------------------------------------------------------------
def canonical(ablation: str) -> str:
    """The first ablation with the same options (gt-perception is full's setting): run once, shown twice."""
    return next(name for name, opts in ABLATIONS.items() if opts == ABLATIONS[ablation])


def done_keys(results: Path) -> set[tuple[str, str]]:
    if not results.exists():
        return set()
    return {(r["ablation"], r["key"]) for r in map(json.loads, results.read_text().splitlines()) if r}


def run_all(items: list[Item], ablations: list[str], out: Path, *, workers: int, redis_url: str,
            progress=None) -> None:
    out.mkdir(parents=True, exist_ok=True)
    results = out / "results.jsonl"
    done = done_keys(results)
    runs = list(dict.fromkeys(canonical(ab) for ab in ablations))
    todo = [(it, ab) for ab in runs for it in items if (ab, it.key) not in done]
    if progress is not None:
        progress(0, len(todo))
    if not todo:
        return
    with ProcessPoolExecutor(max_workers=workers, initializer=_init, initargs=(redis_url,)) as pool, \
            results.open("a") as fh:
        futures = {pool.submit(run_item, it, ab): it for it, ab in todo}
        for n, f in enumerate(as_completed(futures), 1):
            fh.write(json.dumps({**f.result(), "task": replay_task(futures[f], out)}) + "\n")
            fh.flush()
            if progress is not None:
                progress(n, len(todo))


def table(results: Path, ablations: list[str], keys: set[str] | None = None) -> dict[str, dict[str, Any]]:
    rows = [json.loads(line) for line in results.read_text().splitlines() if line.strip()] if results.exists() else []
    out: dict[str, dict[str, Any]] = {}
    for ab in ablations:
        mine = [r for r in rows if r["ablation"] == canonical(ab) and (keys is None or r["key"] in keys)]
        metrics = [EpisodeMetrics.model_validate(r["metrics"]) if r.get("metrics") else
                   EpisodeMetrics(success=False, goal_conditions_met=0, goal_conditions_total=1, steps=0)
                   for r in mine]
        agg = aggregate(metrics).as_dict()
        agg["replans"] = sum(r.get("replans", 0) for r in mine)
        out[ab] = agg
    return out


def markdown(summary: dict[str, dict[str, Any]]) -> str:
    def pct(v: float | None) -> str:
        return "—" if v is None else f"{100 * v:.1f}"

    lines = ["| ablation | n | SR | PLWSR | GC | PLWGC | HLP ACC | mean steps | re-plans |",
             "|---|---|---|---|---|---|---|---|---|"]
    for ab, m in summary.items():
        lines.append(f"| {ab} | {m['n']} | {pct(m['sr'])} | {pct(m['plwsr'])} | {pct(m['gc'])} | {pct(m['plwgc'])} "
                     f"| {pct(m['hlp_acc'])} | {m['mean_steps']:.1f} | {m['replans']} |")
    return "\n".join(lines)


def chart_png(summary: dict[str, dict[str, Any]], path: Path) -> None:
    """A grouped bar chart (SR, PLWSR, GC, PLWGC, HLP ACC per ablation), drawn with OpenCV."""
    import cv2
    import numpy as np

    names = ["sr", "plwsr", "gc", "plwgc", "hlp_acc"]
    colours = [(180, 119, 31), (14, 127, 255), (44, 160, 44), (40, 39, 214), (189, 103, 148)]
    w, h, pad = 140 * max(1, len(summary)) + 120, 420, 60
    img = np.full((h, w, 3), 255, np.uint8)
    cv2.line(img, (pad, h - pad), (w - 20, h - pad), (0, 0, 0), 1)
    for tick in range(0, 101, 20):
        y = int(h - pad - tick / 100 * (h - 2 * pad))
        cv2.putText(img, str(tick), (15, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
        cv2.line(img, (pad - 4, y), (w - 20, y), (225, 225, 225), 1)
    for g, (ab, m) in enumerate(summary.items()):
        x0 = pad + 10 + g * 140
        for k, name in enumerate(names):
            v = m.get(name) or 0.0
            top = int(h - pad - v * (h - 2 * pad))
            cv2.rectangle(img, (x0 + k * 22, top), (x0 + k * 22 + 18, h - pad), colours[k], -1)
        cv2.putText(img, ab[:16], (x0, h - pad + 20), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    for k, name in enumerate(names):
        cv2.rectangle(img, (pad + k * 90, 12), (pad + k * 90 + 12, 24), colours[k], -1)
        cv2.putText(img, name.upper(), (pad + k * 90 + 16, 23), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.imwrite(str(path), img)
