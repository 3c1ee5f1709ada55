"""The viewer's HTML: small server-rendered pages; the episode page's live parts are drawn by viewer.js."""

from __future__ import annotations

from html import escape
from typing import Any, get_args

from robogpt_shared.contracts.orchestrator import EpisodeOptions, EpisodeSummary
from robogpt_shared.contracts.viewer import EvaluationResponse, EvaluationSummary

PERCEPTION_BACKENDS = get_args(EpisodeOptions.model_fields["perception_backend"].annotation)
DEFAULT_OPTIONS = EpisodeOptions()
TABLE_COLUMNS = (("sr", "SR"), ("plwsr", "PLWSR"), ("gc", "GC"), ("plwgc", "PLWGC"), ("hlp_acc", "HLP ACC"))


def layout(title: str, body: str, *, scripts: tuple[str, ...] = ()) -> str:
    tags = "".join(f'<script src="/static/{s}" defer></script>' for s in scripts)
    return f"""<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{escape(title)} · RoboGPT</title>
<link rel="stylesheet" href="/static/viewer.css">
{tags}
</head>
<body>
<a class="skip" href="#main">Skip to content</a>
<header class="top"><a class="brand" href="/">RoboGPT</a><nav aria-label="Site"><a href="/">Episodes</a>
<a href="/#evaluations">Evaluations</a><a href="/docs">API</a></nav></header>
<main id="main" tabindex="-1">
{body}
</main>
</body>
</html>
"""


def not_found_page(what: str, hint: str = "") -> str:
    body = f"""<h1>Not found</h1>
<p class="notice" role="alert">{escape(what)}</p>
<p>{escape(hint)}</p>
<p><a href="/">Back to the episodes</a></p>"""
    return layout("Not found", body)


def _pct(v: Any) -> str:
    return "—" if v is None else f"{100 * float(v):.1f}"


def _status(status: str) -> str:
    return f'<span class="status status-{escape(status)}">{escape(status)}</span>'


def episode_rows(episodes: list[EpisodeSummary]) -> str:
    rows = []
    for e in episodes:
        m = e.metrics
        sr = "—" if m is None else ("✓ success" if m.success else "✗ fail")
        gc = "—" if m is None else f"{m.goal_conditions_met}/{m.goal_conditions_total}"
        rows.append(
            f'<tr><td><a href="/episodes/{escape(e.episode_id)}/view">{escape(e.instruction[:140])}</a></td>'
            f"<td>{_status(e.status.value)}</td><td>{sr}</td><td>{gc}</td><td class=num>{e.steps_taken}</td>"
            f'<td><time datetime="{e.created_at.isoformat()}">{e.created_at:%Y-%m-%d %H:%M:%S}</time></td></tr>')
    return "".join(rows) or '<tr><td colspan="6">No episodes yet: start one with the form.</td></tr>'


def _options(values: tuple[str, ...], selected: str) -> str:
    return "".join(f'<option value="{v}"{" selected" if v == selected else ""}>{v}</option>' for v in values)


def index_page(episodes: list[EpisodeSummary], tasks: list[dict[str, str]], evaluations: list[EvaluationSummary],
               planner_backends: tuple[str, ...]) -> str:
    """`planner_backends`: what the planner registers (GET /backends), and `reference`."""
    groups: dict[str, list[dict[str, str]]] = {}
    for t in tasks:
        groups.setdefault(t["group"], []).append(t)
    picker = "".join(
        f'<optgroup label="{escape(g)}">' + "".join(
            f'<option value="{escape(t["value"])}" data-instruction="{escape(t.get("instruction") or "")}"'
            f' data-steps="{escape(t.get("steps") or "")}">'
            f'{escape(t["label"])}</option>' for t in items) + "</optgroup>" for g, items in groups.items())
    evals = "".join(
        f'<li><a href="/evaluations/{escape(e.name)}/view">{escape(e.name)}</a> — {e.episodes} episodes, '
        f'{escape(", ".join(e.ablations))}</li>' for e in evaluations) or "<li>No evaluation folders configured "\
        "(ORCHESTRATOR_EVAL_DIRS), or none holds a results.jsonl.</li>"
    body = f"""<h1>Episodes</h1>
<section aria-labelledby="start-h" class="card">
<h2 id="start-h">Start an episode</h2>
<form id="start-form" class="start" novalidate>
  <div class="field wide"><label for="task">Task</label>
    <select id="task" name="task" required>{picker}</select></div>
  <div class="field wide"><label for="instruction">Instruction</label>
    <input id="instruction" name="instruction" type="text" required maxlength="2000" autocomplete="off"
      placeholder="e.g. Put the soap bottle in the cabinet under the sink."></div>
  <div class="field wide"><label for="steps">Step-by-step instructions (optional, one a line)</label>
    <textarea id="steps" name="step_instructions" rows="3" autocomplete="off"
      placeholder="e.g. Turn left and go to the toilet.&#10;Pick up the soap bottle from the toilet."></textarea>
    <button type="button" id="fill-steps" class="small">Use the task's own steps</button></div>
  <div class="field"><label for="planner">Planner backend</label>
    <select id="planner" name="planner_backend">{_options(planner_backends, DEFAULT_OPTIONS.planner_backend)}</select></div>
  <div class="field"><label for="perception">Perception backend</label>
    <select id="perception" name="perception_backend">{_options(PERCEPTION_BACKENDS, DEFAULT_OPTIONS.perception_backend)}</select></div>
  <div class="field"><label for="max-steps">Max steps</label>
    <input id="max-steps" name="max_steps" type="number" min="1" max="1000" value="1000" inputmode="numeric"></div>
  <div class="field check"><input id="replan" name="replan" type="checkbox" checked>
    <label for="replan">Re-Plan on</label></div>
  <div class="field"><button type="submit" id="start">Start episode</button></div>
  <p id="start-error" class="error" role="alert" aria-live="assertive"></p>
</form>
</section>
<section aria-labelledby="recent-h">
<h2 id="recent-h">Recent episodes</h2>
<table class="list" aria-describedby="recent-h">
<thead><tr><th scope="col">Instruction</th><th scope="col">Status</th><th scope="col">SR</th><th scope="col">GC</th>
<th scope="col">Steps</th><th scope="col">Created (UTC)</th></tr></thead>
<tbody id="episode-rows" aria-live="polite">{episode_rows(episodes)}</tbody>
</table>
</section>
<section aria-labelledby="evaluations-h" id="evaluations">
<h2 id="evaluations-h">Evaluations</h2>
<ul>{evals}</ul>
</section>"""
    return layout("Episodes", body, scripts=("index.js",))


def episode_page(title: str, replay_url: str, events_url: str | None, back: tuple[str, str]) -> str:
    """The episode page; its video (`…/video.mp4`, `…/video.gif` beside `replay_url`) is offered once it ends."""
    events = f' data-events="{escape(events_url)}"' if events_url else ""
    video = replay_url.removesuffix("/replay") + "/video"
    body = f"""<p class="crumbs"><a href="{escape(back[0])}">{escape(back[1])}</a></p>
<div id="viewer" data-replay="{escape(replay_url)}"{events}>
<h1 id="instruction">{escape(title)}</h1>
<p class="meta"><span id="status" class="status">loading…</span> <span id="task-ref"></span></p>
<p id="downloads" hidden><a id="download-video" href="{escape(video)}.mp4" download
  title="the RGB view and the top-down map, one frame per step">Download video</a> (MP4, or
  <a id="download-gif" href="{escape(video)}.gif" download>GIF</a>; replayed when asked, so a long episode takes a while)</p>
<div class="grid">
  <section class="card frames" aria-labelledby="frames-h">
    <h2 id="frames-h">What the robot sees</h2>
    <div id="waiting" class="waiting" role="status">Waiting for the first frame…</div>
    <div id="views" class="views" hidden>
      <figure><img id="view-rgb" alt="egocentric RGB frame" width="300" height="300"><figcaption>RGB</figcaption></figure>
      <figure><img id="view-depth" alt="depth (near is bright)" width="300" height="300"><figcaption>Depth</figcaption></figure>
      <figure><img id="view-segmentation" alt="instance segmentation" width="300" height="300"><figcaption>Segmentation</figcaption></figure>
    </div>
    <div class="controls">
      <button type="button" id="prev" aria-label="Previous step">◀</button>
      <label for="step-slider" class="sr-only">Step</label>
      <input type="range" id="step-slider" min="0" max="0" value="0" step="1" disabled>
      <button type="button" id="next" aria-label="Next step">▶</button>
      <output id="step-counter" for="step-slider" aria-live="polite">Step 0 / 0</output>
      <span class="check"><input type="checkbox" id="follow" checked><label for="follow">Follow live</label></span>
    </div>
    <p id="frame-note" class="note"></p>
  </section>
  <section class="card map" aria-labelledby="map-h">
    <h2 id="map-h">Semantic map</h2>
    <svg id="map" role="img" aria-labelledby="map-h map-desc" viewBox="0 0 10 10" preserveAspectRatio="xMidYMid meet"></svg>
    <p id="map-desc" class="note">The agent's path (recorded poses), where it stands, and the objects it has seen.</p>
  </section>
  <section class="card plan" aria-labelledby="plan-h">
    <h2 id="plan-h">Plan</h2>
    <ol id="plan"></ol>
    <h3>Re-plans</h3>
    <ul id="replans"><li class="none">none</li></ul>
  </section>
  <section class="card metrics" aria-labelledby="metrics-h">
    <h2 id="metrics-h">Metrics</h2>
    <dl id="metrics"></dl>
  </section>
  <section class="card log" aria-labelledby="log-h">
    <h2 id="log-h">Action log</h2>
    <div class="scroll" tabindex="0" aria-label="action log, scrollable">
    <table><thead><tr><th scope="col">#</th><th scope="col">Action</th><th scope="col">Object</th>
    <th scope="col">Plan step</th><th scope="col">Result</th></tr></thead><tbody id="log"></tbody></table>
    </div>
  </section>
</div>
</div>"""
    return layout(title, body, scripts=("viewer.js",))


BAR_COLOURS = ("#1f77b4", "#c45a00", "#2c8a2c", "#c62828", "#7b52a8")


def bar_chart(table: dict[str, dict[str, Any]]) -> str:
    """SR, PLWSR, GC, PLWGC and HLP ACC per ablation as grouped bars (SVG, one <title> per bar)."""
    bar, gap, group_pad, h, left, top, bottom = 18, 3, 28, 220, 40, 34, 40
    group_w = len(TABLE_COLUMNS) * (bar + gap) + group_pad
    width = max(left + max(1, len(table)) * group_w, left + len(TABLE_COLUMNS) * 92) + 10
    parts = [f'<svg class="bars" role="img" aria-label="bar chart of the ablation table" width="{width}" '
             f'height="{top + h + bottom}" viewBox="0 0 {width} {top + h + bottom}">']
    for tick in range(0, 101, 20):
        y = top + h - tick / 100 * h
        parts.append(f'<line class="grid-line" x1="{left}" x2="{width - 10}" y1="{y}" y2="{y}"/>'
                     f'<text x="{left - 6}" y="{y + 4}" text-anchor="end">{tick}</text>')
    for k, (_, label) in enumerate(TABLE_COLUMNS):
        x = left + k * 92
        parts.append(f'<rect x="{x}" y="6" width="12" height="12" fill="{BAR_COLOURS[k]}"/>'
                     f'<text x="{x + 16}" y="16">{label}</text>')
    for g, (ablation, m) in enumerate(table.items()):
        x0 = left + g * group_w + group_pad / 2
        for k, (key, label) in enumerate(TABLE_COLUMNS):
            v = float(m.get(key) or 0.0)
            bh = max(v * h, 0.5)
            parts.append(f'<rect x="{x0 + k * (bar + gap)}" y="{top + h - bh}" width="{bar}" height="{bh}" '
                         f'fill="{BAR_COLOURS[k]}"><title>{escape(ablation)} {label}: {_pct(m.get(key))}</title></rect>')
        parts.append(f'<text x="{x0}" y="{top + h + 18}">{escape(ablation[:18])}</text>')
    parts.append(f'<line class="axis" x1="{left}" x2="{width - 10}" y1="{top + h}" y2="{top + h}"/></svg>')
    return "".join(parts)


def evaluation_page(e: EvaluationResponse) -> str:
    head = "".join(f'<th scope="col" class="num">{label}</th>' for _, label in TABLE_COLUMNS)
    table = "".join(
        f'<tr><th scope="row">{escape(ab)}</th><td class=num>{m.get("n", "—")}</td>'
        + "".join(f"<td class=num>{_pct(m.get(k))}</td>" for k, _ in TABLE_COLUMNS)
        + f'<td class=num>{m.get("replans", "—")}</td></tr>' for ab, m in e.table.items())
    chart = bar_chart(e.table) if e.table else ""
    if e.chart:
        chart += f'<p class="note">The same chart as the evaluation drew it: <a href="{escape(e.chart)}">table.png</a></p>'

    rows = []
    for r in e.rows:
        m = r.metrics
        result = "✓ success" if m and m.success else "✗ fail"
        gc = "—" if m is None else f"{m.goal_conditions_met}/{m.goal_conditions_total}"
        link = (f'<a href="/evaluations/{escape(e.name)}/episodes/{r.index}/view" '
                f'aria-label="replay {escape(r.key)} ({escape(r.ablation)})">replay</a>' if r.replayable
                else '<span title="this result line predates replay data">no replay data</span>')
        rows.append(f'<tr class="{"ok" if m and m.success else "failed"}"><td>{escape(r.key)}</td><td>{escape(r.ablation)}</td>'
                    f"<td>{result}</td><td>{escape(r.failure or '')}</td><td class=num>{gc}</td>"
                    f'<td class=num>{m.steps if m else "—"}</td><td class=num>{r.replans}</td><td>{link}</td></tr>')
    body = f"""<p class="crumbs"><a href="/#evaluations">Evaluations</a></p>
<h1>Evaluation {escape(e.name)}</h1>
<section class="card" aria-labelledby="table-h"><h2 id="table-h">Ablations</h2>
<table class="list"><thead><tr><th scope="col">ablation</th><th scope="col" class="num">n</th>{head}<th scope="col" class="num">re-plans</th></tr></thead>
<tbody>{table or '<tr><td colspan="8">No table.json in this folder.</td></tr>'}</tbody></table>
{chart}
</section>
<section class="card" aria-labelledby="eps-h"><h2 id="eps-h">Episodes</h2>
<p class="check"><input type="checkbox" id="failed-only"><label for="failed-only">Failed episodes only</label></p>
<table class="list" id="eval-rows"><thead><tr><th scope="col">episode</th><th scope="col">ablation</th><th scope="col">result</th>
<th scope="col">failure</th><th scope="col" class="num">GC</th><th scope="col" class="num">steps</th><th scope="col" class="num">re-plans</th><th scope="col">replay</th></tr></thead>
<tbody>{"".join(rows)}</tbody></table>
</section>"""
    return layout(f"Evaluation {e.name}", body, scripts=("evaluation.js",))
