// The episode page: state and steps from {replay}, frames from {frames}/{k}, live updates from the
// episode's server-sent events. No build step, no dependencies.
"use strict";

(function () {
  const root = document.getElementById("viewer");
  if (!root) return;
  const $ = (id) => document.getElementById(id);
  const ui = {
    status: $("status"), task: $("task-ref"), waiting: $("waiting"), views: $("views"),
    slider: $("step-slider"), counter: $("step-counter"), prev: $("prev"), next: $("next"),
    follow: $("follow"), note: $("frame-note"), map: $("map"), plan: $("plan"), replans: $("replans"),
    metrics: $("metrics"), log: $("log"), downloads: $("downloads"),
    img: { rgb: $("view-rgb"), depth: $("view-depth"), segmentation: $("view-segmentation") },
  };
  const st = { episode: null, steps: [], frames: "", shown: -1, wanted: 0, loading: false, info: null,
               subgoal: null, es: null };

  function text(el, value) { el.textContent = value == null ? "" : String(value); }
  function el(tag, attrs, children) {
    const node = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "text") node.textContent = v; else node.setAttribute(k, v);
    }
    for (const c of children || []) node.appendChild(c);
    return node;
  }
  async function getJSON(url) {
    const r = await fetch(url, { headers: { Accept: "application/json" } });
    const body = await r.json().catch(() => ({}));
    if (!r.ok) { const e = new Error((body.error && body.error.message) || r.statusText); e.code = body.error && body.error.code; throw e; }
    return body;
  }

  // ---- the episode: status, plan, re-plans, metrics, log ----------------------------------------
  function renderStatus() {
    const e = st.episode;
    text(ui.status, e.status);
    ui.status.className = "status status-" + e.status;
    const t = e.task || {};
    text(ui.task, t.trajectory || t.file || (t.kind === "procedural" ? "procedural task" : ""));
  }
  function currentPlanStep() {
    if (st.episode.live && ui.follow.checked && st.subgoal != null) return st.subgoal;
    const k = st.shown;
    if (k > 0 && st.steps[k - 1]) return st.steps[k - 1].plan_step;  // null: an action outside the plan (the first look around)
    return st.episode.live ? st.subgoal : null;
  }
  function renderPlan() {
    const cur = currentPlanStep();
    ui.plan.replaceChildren(...(st.episode.plan.length ? st.episode.plan.map((p, i) => {
      const li = el("li", { text: p });
      if (i === cur) { li.className = "current"; li.setAttribute("aria-current", "step"); }
      return li;
    }) : [el("li", { class: "none", text: st.episode.live ? "planning…" : "no plan" })]));
  }
  function renderReplans() {
    const rs = st.episode.replans;
    ui.replans.replaceChildren(...(rs.length ? rs.map((r) => el("li", {
      text: `${r.target} → ${r.replacement || "(none)"} (${Number(r.similarity).toFixed(2)})`,
    })) : [el("li", { class: "none", text: "none" })]));
  }
  function renderMetrics() {
    const e = st.episode, m = e.metrics;
    const rows = [["Status", e.status], ["Steps", Math.max(e.steps_taken, st.steps.length)],
                  ["Failed actions", Math.max(e.failed_actions, st.steps.filter((s) => !s.success).length)]];
    if (m) {
      rows.push(["SR", m.success ? "1 (success)" : "0"], ["GC", `${m.goal_conditions_met}/${m.goal_conditions_total}`],
                ["Expert steps", m.expert_steps == null ? "—" : m.expert_steps],
                ["HLP correct", m.hlp_correct == null ? "—" : (m.hlp_correct ? "yes" : "no")]);
    }
    if (e.failure) rows.push(["Failure", e.failure.message && e.failure.message !== e.failure.code
      ? `${e.failure.code}: ${e.failure.message}` : e.failure.code]);
    const o = e.options || {};
    rows.push(["Planner", o.planner_backend || "robo"], ["Perception", o.perception_backend || "gt"],
              ["Re-Plan", o.replan === false ? "off" : "on"]);
    ui.metrics.replaceChildren(...rows.flatMap(([k, v]) => [el("dt", { text: k }), el("dd", { text: String(v) })]));
  }
  function logRow(s) {
    const tr = el("tr", { "data-step": String(s.index + 1), tabindex: "-1" }, [
      el("td", { class: "num", text: String(s.index + 1) }), el("td", { text: s.action }),
      el("td", { text: s.object_id || "" }), el("td", { class: "num", text: s.plan_step == null ? "" : String(s.plan_step + 1) }),
      el("td", { class: s.success ? "ok" : "bad", text: s.success ? "ok" : ("failed" + (s.error_message ? ": " + s.error_message : "")) }),
    ]);
    tr.addEventListener("click", () => { ui.follow.checked = false; show(s.index + 1); });
    return tr;
  }
  function renderLog() { ui.log.replaceChildren(...st.steps.map(logRow)); }

  // ---- frames ------------------------------------------------------------------------------------
  function setRange() {
    const n = st.steps.length;
    ui.slider.max = String(n);
    ui.slider.disabled = n === 0;
    ui.prev.disabled = ui.next.disabled = n === 0;
    if (n === 0) { ui.waiting.hidden = false; ui.views.hidden = true; }
    text(ui.counter, `Step ${Math.max(st.shown, 0)} / ${n}`);
  }
  function show(k) {
    const n = st.steps.length;
    if (n === 0) return;
    st.wanted = Math.max(0, Math.min(n, k));
    ui.slider.value = String(st.wanted);
    text(ui.counter, `Step ${st.wanted} / ${n}`);
    pump();
  }
  function loaded(img) {
    return new Promise((resolve) => {
      if (img.complete && img.naturalWidth) return resolve();
      img.onload = img.onerror = () => resolve();
    });
  }
  async function pump() {  // one frame at a time: a live episode never floods the replay
    if (st.loading || st.wanted === st.shown) return;
    st.loading = true;
    const k = st.wanted;
    try {
      const info = await getJSON(`${st.frames}/${k}`);
      const imgs = Object.entries(ui.img).map(([view, img]) => { img.src = info.images[view]; return loaded(img); });
      await Promise.all(imgs);
      st.info = info; st.shown = k;
      ui.waiting.hidden = true; ui.views.hidden = false;
      text(ui.note, info.diverged_at != null ? `Note: the replay differs from the recording from step ${info.diverged_at}.`
        : (info.action ? `Step ${k}: ${info.action.action}${info.action.object_id ? " " + info.action.object_id : ""}`
          + (info.action.success ? "" : " (failed)") : "Step 0: the start, before any action."));
      highlightLog(k);
      renderPlan();
      drawMap();
    } catch (err) {
      if (err.code === "frame_not_ready") { ui.waiting.hidden = false; ui.views.hidden = true; }
      else text(ui.note, "Could not load the frame: " + err.message);
      st.shown = -1;
      st.loading = false;
      return;
    }
    st.loading = false;
    text(ui.counter, `Step ${st.shown} / ${st.steps.length}`);
    if (st.wanted !== st.shown) pump();
  }
  function highlightLog(k) {
    for (const tr of ui.log.querySelectorAll("tr.current")) tr.classList.remove("current");
    const row = ui.log.querySelector(`tr[data-step="${k}"]`);
    if (row) { row.classList.add("current"); row.scrollIntoView({ block: "nearest" }); }
  }

  // ---- the map: path from the recorded poses, the agent, the objects seen -------------------------
  const SVG = "http://www.w3.org/2000/svg";
  function svg(tag, attrs) {
    const node = document.createElementNS(SVG, tag);
    for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
    return node;
  }
  function drawMap() {
    const k = Math.max(st.shown, 0);
    const pts = [];
    if (st.start) pts.push([st.start.x, st.start.z]);
    for (const s of st.steps.slice(0, k)) if (s.pose) pts.push([s.pose.x, s.pose.z]);
    const info = st.info;
    const known = info ? info.known : [];
    const all = pts.concat(known.map((o) => [o.x, o.z]));
    if (!all.length) {
      ui.map.setAttribute("viewBox", "0 0 10 10");
      const t = svg("text", { x: 5, y: 5, class: "empty", "text-anchor": "middle" });
      t.textContent = "Nothing mapped yet";
      ui.map.replaceChildren(t);
      return;
    }
    const xs = all.map((p) => p[0]), zs = all.map((p) => p[1]);
    const pad = 0.6, x0 = Math.min(...xs) - pad, x1 = Math.max(...xs) + pad;
    const z0 = Math.min(...zs) - pad, z1 = Math.max(...zs) + pad;
    const w = Math.max(x1 - x0, 2), h = Math.max(z1 - z0, 2);
    ui.map.setAttribute("viewBox", `${x0} ${-z1} ${w} ${h}`);  // +z up: draw at (x, -z)
    const font = Math.max(w, h) / 38;  // labels about the same size on screen, whatever the room's size
    const nodes = [svg("rect", { x: x0, y: -z1, width: w, height: h, class: "map-bg" })];
    const target = (() => {
      const i = currentPlanStep(); const p = i != null ? st.episode.plan[i] : null;
      return p ? p.split(" ").slice(1).join(" ") : null;
    })();
    const placed = [];  // label boxes already drawn: a label that would overlap one is left to the tooltip
    const order = known.slice().sort((a, b) => (b.object_type === target) - (a.object_type === target));
    for (const o of order) {
      const hit = o.object_type === target;
      const dot = svg("circle", { cx: o.x, cy: -o.z, r: (hit ? 0.9 : 0.5) * font, class: hit ? "obj target" : "obj" });
      const title = svg("title", {}); title.textContent = `${o.object_type}: ${o.object_id} (seen at step ${o.first_seen})`;
      dot.appendChild(title);
      nodes.push(dot);
      const box = { x: o.x + 0.7 * font, y: -o.z - 0.9 * font, w: 0.58 * font * o.object_type.length, h: 1.2 * font };
      const free = !placed.some((b) => box.x < b.x + b.w && b.x < box.x + box.w && box.y < b.y + b.h && b.y < box.y + box.h);
      if (hit || free) {
        placed.push(box);
        const label = svg("text", { x: box.x, y: box.y + box.h * 0.8, class: hit ? "label target" : "label",
                                    "font-size": (hit ? 1.15 : 1) * font });
        label.textContent = o.object_type;
        nodes.push(label);
      }
    }
    if (pts.length > 1) nodes.push(svg("polyline", { points: pts.map((p) => `${p[0]},${-p[1]}`).join(" "), class: "path",
                                                     "stroke-width": font / 3 }));
    const pose = info ? info.pose : null;
    if (pose) {
      const a = (pose.rotation * Math.PI) / 180, x = pose.x, z = pose.z;
      const size = Math.max(0.3, 2.2 * font);
      const tip = [x + size * Math.sin(a), z + size * Math.cos(a)];
      const l = [x + 0.45 * size * Math.sin(a - 2.3), z + 0.45 * size * Math.cos(a - 2.3)];
      const r = [x + 0.45 * size * Math.sin(a + 2.3), z + 0.45 * size * Math.cos(a + 2.3)];
      nodes.push(svg("polygon", { points: [tip, l, r].map((p) => `${p[0]},${-p[1]}`).join(" "), class: "agent" }));
    }
    ui.map.replaceChildren(...nodes);
  }

  // ---- live: the episode's events ------------------------------------------------------------------
  function follow(url) {
    const es = new EventSource(url);
    st.es = es;
    es.addEventListener("plan", (ev) => { st.episode.plan = JSON.parse(ev.data).plan; renderPlan(); });
    es.addEventListener("subgoal", (ev) => {
      const d = JSON.parse(ev.data); st.subgoal = d.index;
      if (st.episode.plan[d.index] !== d.step) st.episode.plan[d.index] = d.step;
      renderPlan();
    });
    let replans = 0;  // the stream starts from the first event: skip the re-plans the state already has
    es.addEventListener("replan", (ev) => {
      replans += 1;
      if (replans > st.episode.replans.length) { st.episode.replans.push(JSON.parse(ev.data)); renderReplans(); }
    });
    es.addEventListener("step", (ev) => {
      const s = JSON.parse(ev.data);
      if (s.index < st.steps.length) return;  // already loaded with the replay
      st.steps.push(s);
      ui.log.appendChild(logRow(s));
      setRange();
      renderMetrics();
      if (ui.follow.checked) show(st.steps.length); else text(ui.counter, `Step ${Math.max(st.shown, 0)} / ${st.steps.length}`);
    });
    es.addEventListener("status", async (ev) => {
      const d = JSON.parse(ev.data);
      if (!["succeeded", "failed", "cancelled"].includes(d.status)) { st.episode.status = d.status; renderStatus(); return; }
      es.close();
      try {
        await load(false);  // the final status together with the final plan, metrics and failure
      } catch (err) {
        st.episode.status = d.status; renderStatus();
        text(ui.note, "Could not load the episode: " + err.message);
      }
    });
  }

  async function load(first) {
    const data = await getJSON(root.dataset.replay);
    st.episode = data.episode; st.frames = data.frames;
    if (data.steps.length >= st.steps.length) st.steps = data.steps;
    if (st.subgoal == null && st.episode.live) st.subgoal = st.episode.step_index;
    renderStatus(); renderPlan(); renderReplans(); renderMetrics(); renderLog(); setRange();
    if (!st.episode.live) ui.follow.parentElement.hidden = true;
    if (ui.downloads) ui.downloads.hidden = st.episode.live;  // a video is of a finished episode
    if (!st.episode.live && !st.steps.length) text(ui.waiting, "No frames: this episode ended before its first action.");
    if (first) {
      if (st.steps.length) {
        getJSON(`${st.frames}/0`).then((i) => { st.start = i.pose; drawMap(); }).catch(() => {});
        show(st.episode.live ? st.steps.length : 0);
      }
      if (st.episode.live && root.dataset.events) follow(root.dataset.events);
    } else if (st.shown >= 0) { highlightLog(st.shown); drawMap(); }
  }

  ui.slider.addEventListener("input", () => { ui.follow.checked = false; show(Number(ui.slider.value)); });
  ui.prev.addEventListener("click", () => { ui.follow.checked = false; show(st.wanted - 1); });
  ui.next.addEventListener("click", () => { ui.follow.checked = false; show(st.wanted + 1); });
  ui.follow.addEventListener("change", () => { if (ui.follow.checked) show(st.steps.length); });
  document.addEventListener("keydown", (ev) => {
    if (ev.target.closest && ev.target.closest("input, select, textarea, button")) return;
    if (ev.key === "ArrowLeft") { ui.follow.checked = false; show(st.wanted - 1); }
    if (ev.key === "ArrowRight") { ui.follow.checked = false; show(st.wanted + 1); }
  });
  load(true).catch((err) => { text(ui.status, "error"); text(ui.note, "Could not load the episode: " + err.message); });
})();
