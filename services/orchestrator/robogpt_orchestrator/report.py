"""The tables of `robogpt eval episodes`: overall and per task type, with confidence intervals and the
setting they were measured in, as JSON, markdown, CSV and a chart.

Every episode of results.jsonl counts. One that was refused or crashed carries the metrics of an
agent that did nothing (robogpt_cli.evaluation.null_metrics: the task's real goal-condition total at its initial
state, its expert length, 0 steps), as ALFRED's eval_task.py scores an agent that stops at once; one
whose task could not even be reset has no goal to score and is counted apart (`unscored`), as a
failure with one unmet condition.

95 % intervals: Wilson's score interval for SR (a proportion); for GC, a micro-average over
episodes, a percentile bootstrap over episodes (1,000 resamples, seeded, so a table is reproducible).
"""

from __future__ import annotations

import csv
import io
import json
import math
import random
from pathlib import Path
from typing import Any

from robogpt_shared.contracts.episode import EpisodeMetrics
from robogpt_shared.plan.expand import TaskType

from robogpt_orchestrator.metrics import aggregate

Z95 = 1.959964
BOOTSTRAP = 1000
COLUMNS = ("sr", "gc", "plwsr", "plwgc", "hlp_acc")
TASK_TYPES = tuple(t.value for t in TaskType)  # ALFRED's seven, in its order
UNSCORED = EpisodeMetrics(success=False, goal_conditions_met=0, goal_conditions_total=1, steps=0)


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson's score interval for a proportion (0, 0 when n is 0)."""
    if n == 0:
        return 0.0, 0.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def bootstrap_gc(metrics: list[EpisodeMetrics], resamples: int = BOOTSTRAP, seed: int = 0) -> tuple[float, float]:
    """The 2.5 and 97.5 percentiles of GC over episode resamples (ALFRED's GC: completed / total)."""
    if not metrics:
        return 0.0, 0.0
    met = [m.goal_conditions_met for m in metrics]
    tot = [m.goal_conditions_total for m in metrics]
    rng, n, values = random.Random(seed), len(metrics), []
    for _ in range(resamples):
        idx = [rng.randrange(n) for _ in range(n)]
        total = sum(tot[i] for i in idx)
        values.append(sum(met[i] for i in idx) / total if total else 0.0)
    values.sort()
    return values[int(0.025 * (resamples - 1))], values[int(round(0.975 * (resamples - 1)))]


def _metrics(row: dict[str, Any]) -> EpisodeMetrics:
    return EpisodeMetrics.model_validate(row["metrics"]) if row.get("metrics") else UNSCORED


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """One block of the table: the aggregate, its intervals, and how many episodes failed before acting."""
    metrics = [_metrics(r) for r in rows]
    out = aggregate(metrics).as_dict()
    successes = sum(m.success for m in metrics)
    out["sr_ci"] = list(wilson(successes, len(metrics)))
    out["gc_ci"] = list(bootstrap_gc(metrics))
    out["replans"] = sum(r.get("replans", 0) for r in rows)
    out["not_run"] = sum(1 for r in rows if r.get("not_run") and r.get("metrics"))
    out["unscored"] = sum(1 for r in rows if not r.get("metrics"))
    return out


def task_type_of(row: dict[str, Any]) -> str | None:
    """The row's ALFRED task type: recorded by the run, else read from an ALFRED id's task folder."""
    if row.get("task_type"):
        return row["task_type"]
    for part in str(row.get("key", "")).split("/"):
        head = part.split("-", 1)[0]
        if head in TASK_TYPES:
            return head
    return None


def tables(rows: list[dict[str, Any]], ablations: list[str], keys: set[str] | None = None
           ) -> dict[str, dict[str, Any]]:
    """{ablation: {overall figures..., "by_task_type": {type: figures}}} over the rows of each ablation."""
    out: dict[str, dict[str, Any]] = {}
    for ab in ablations:
        mine = [r for r in rows if r["ablation"] == ab and (keys is None or r["key"] in keys)]
        block = summarise(mine)
        by_type: dict[str, list[dict[str, Any]]] = {}
        for r in mine:
            by_type.setdefault(task_type_of(r) or "other", []).append(r)
        order = [t for t in TASK_TYPES if t in by_type] + sorted(t for t in by_type if t not in TASK_TYPES)
        block["by_task_type"] = {t: summarise(by_type[t]) for t in order}
        out[ab] = block
    return out


def read_rows(results: Path) -> list[dict[str, Any]]:
    if not results.exists():
        return []
    return [json.loads(line) for line in results.read_text().splitlines() if line.strip()]


# ---- writing -----------------------------------------------------------------------------------------
def _pct(v: float | None) -> str:
    return "—" if v is None else f"{100 * v:.1f}"


def _ci(lo_hi: list[float]) -> str:
    return f"{100 * lo_hi[0]:.1f}–{100 * lo_hi[1]:.1f}"


def header(setting: dict[str, Any]) -> str:
    """The line that says what a table was measured in."""
    return "Setting: " + "; ".join(f"{k} {v}" for k, v in setting.items())


def markdown(summary: dict[str, dict[str, Any]], setting: dict[str, Any] | None = None,
             legend: dict[str, str] | None = None) -> str:
    lines = [header(setting), ""] if setting else []
    lines += ["| ablation | n | SR (95 % CI) | PLWSR | GC (95 % CI) | PLWGC | HLP ACC | mean steps | re-plans | not run |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for ab, m in summary.items():
        lines.append(f"| {ab} | {m['n']} | {_pct(m['sr'])} ({_ci(m['sr_ci'])}) | {_pct(m['plwsr'])} "
                     f"| {_pct(m['gc'])} ({_ci(m['gc_ci'])}) | {_pct(m['plwgc'])} | {_pct(m['hlp_acc'])} "
                     f"| {m['mean_steps']:.1f} | {m['replans']} | {m['not_run'] + m['unscored']} |")
    for ab, m in summary.items():
        if not m.get("by_task_type"):
            continue
        lines += ["", f"Per task type, {ab}:", "",
                  "| task type | n | SR (95 % CI) | PLWSR | GC (95 % CI) | PLWGC | HLP ACC |", "|---|---|---|---|---|---|---|"]
        for t, b in m["by_task_type"].items():
            lines.append(f"| {t} | {b['n']} | {_pct(b['sr'])} ({_ci(b['sr_ci'])}) | {_pct(b['plwsr'])} "
                         f"| {_pct(b['gc'])} ({_ci(b['gc_ci'])}) | {_pct(b['plwgc'])} | {_pct(b['hlp_acc'])} |")
    if legend:
        lines += ["", "Ablations:"] + [f"- `{ab}`: {text}" for ab, text in legend.items()]
        lines.append("- not run: refused or crashed before acting, scored as an agent that does nothing")
    return "\n".join(lines)


def csv_text(summary: dict[str, dict[str, Any]], setting: dict[str, Any] | None = None) -> str:
    """One row per (ablation, task type), `all` first; the setting in leading `#` comment lines."""
    buf = io.StringIO()
    for k, v in (setting or {}).items():
        buf.write(f"# {k}: {v}\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["ablation", "task_type", "n", *COLUMNS, "sr_ci_lo", "sr_ci_hi", "gc_ci_lo", "gc_ci_hi", "mean_steps"])
    for ab, m in summary.items():
        for t, b in [("all", m), *m.get("by_task_type", {}).items()]:
            w.writerow([ab, t, b["n"], *(("" if b[c] is None else f"{b[c]:.4f}") for c in COLUMNS),
                        *(f"{v:.4f}" for v in (*b["sr_ci"], *b["gc_ci"])), f"{b['mean_steps']:.1f}"])
    return buf.getvalue()


def chart_png(summary: dict[str, dict[str, Any]], path: Path) -> None:
    """Grouped bars (SR, PLWSR, GC, PLWGC, HLP ACC): one group per ablation, then one per task type of
    the first ablation; drawn with OpenCV."""
    import cv2
    import numpy as np

    groups = [(ab, m) for ab, m in summary.items()]
    if summary:
        first = next(iter(summary.values()))
        groups += [(t.replace("pick_", "").replace("_then_place_in_recep", "")[:16], b)
                   for t, b in first.get("by_task_type", {}).items()]
    colours = [(180, 119, 31), (14, 127, 255), (44, 160, 44), (40, 39, 214), (189, 103, 148)]
    w, h, pad = 140 * max(1, len(groups)) + 120, 420, 60
    img = np.full((h, w, 3), 255, np.uint8)
    cv2.line(img, (pad, h - pad), (w - 20, h - pad), (0, 0, 0), 1)
    for tick in range(0, 101, 20):
        y = int(h - pad - tick / 100 * (h - 2 * pad))
        cv2.putText(img, str(tick), (15, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
        cv2.line(img, (pad - 4, y), (w - 20, y), (225, 225, 225), 1)
    for g, (name, m) in enumerate(groups):
        x0 = pad + 10 + g * 140
        for k, col in enumerate(COLUMNS):
            v = m.get(col) or 0.0
            top = int(h - pad - v * (h - 2 * pad))
            cv2.rectangle(img, (x0 + k * 22, top), (x0 + k * 22 + 18, h - pad), colours[k], -1)
        cv2.putText(img, name[:16], (x0, h - pad + 20), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    for k, col in enumerate(COLUMNS):
        cv2.rectangle(img, (pad + k * 90, 12), (pad + k * 90 + 12, 24), colours[k], -1)
        cv2.putText(img, col.upper(), (pad + k * 90 + 16, 23), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.imwrite(str(path), img)
