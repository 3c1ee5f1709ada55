// The episodes page: start an episode from the form, keep the list of recent episodes current.
"use strict";

(function () {
  const form = document.getElementById("start-form");
  const task = document.getElementById("task");
  const instruction = document.getElementById("instruction");
  const error = document.getElementById("start-error");
  const rows = document.getElementById("episode-rows");

  function prefill() {
    const opt = task.options[task.selectedIndex];
    if (opt && opt.dataset.instruction && !instruction.dataset.edited) instruction.value = opt.dataset.instruction;
  }
  const steps = document.getElementById("steps");
  const fillSteps = document.getElementById("fill-steps");
  function offerSteps() {
    const opt = task.options[task.selectedIndex];
    fillSteps.disabled = !(opt && opt.dataset.steps);
  }
  let filled = null;  // the steps last filled from a task: another task's would be wrong for the new one
  fillSteps.addEventListener("click", () => {
    const opt = task.options[task.selectedIndex];
    if (opt && opt.dataset.steps) steps.value = filled = opt.dataset.steps;
  });
  task.addEventListener("change", () => {
    prefill(); offerSteps();
    if (filled !== null && steps.value === filled) steps.value = "";
  });
  offerSteps();
  instruction.addEventListener("input", () => { instruction.dataset.edited = "1"; });
  prefill();

  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    error.textContent = "";
    const text = instruction.value.trim();
    if (!text) { error.textContent = "Write an instruction first."; instruction.focus(); return; }
    const [kind, ...rest] = task.value.split(":");
    const ref = rest.join(":");
    const stepLines = steps.value.split("\n").map((l) => l.trim()).filter(Boolean);
    const body = {
      instruction: text,
      ...(stepLines.length ? { step_instructions: stepLines } : {}),
      task: kind === "file" ? { kind: "alfred", file: ref } : { kind: "alfred", trajectory: ref },
      options: {
        planner_backend: document.getElementById("planner").value,
        perception_backend: document.getElementById("perception").value,
        replan: document.getElementById("replan").checked,
        max_steps: Number(document.getElementById("max-steps").value) || 1000,
      },
    };
    const button = document.getElementById("start");
    button.disabled = true;
    try {
      const r = await fetch("/episodes", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
      const data = await r.json().catch(() => ({}));
      if (!r.ok) throw new Error((data.error && `${data.error.code}: ${data.error.message}`) || r.statusText);
      window.location.assign(`/episodes/${data.episode_id}/view`);
    } catch (err) {
      error.textContent = "Could not start the episode — " + err.message;
      button.disabled = false;
    }
  });

  function cell(text, cls) { const td = document.createElement("td"); td.textContent = text; if (cls) td.className = cls; return td; }
  async function refresh() {
    try {
      const r = await fetch("/episodes?limit=50");
      if (!r.ok) return;
      const data = await r.json();
      if (!data.episodes.length) return;
      rows.replaceChildren(...data.episodes.map((e) => {
        const tr = document.createElement("tr");
        const td = document.createElement("td");
        const a = document.createElement("a");
        a.href = `/episodes/${e.episode_id}/view`; a.textContent = e.instruction.slice(0, 140);
        td.appendChild(a); tr.appendChild(td);
        const status = document.createElement("span");
        status.className = "status status-" + e.status; status.textContent = e.status;
        const st = document.createElement("td"); st.appendChild(status); tr.appendChild(st);
        const m = e.metrics;
        tr.appendChild(cell(m ? (m.success ? "✓ success" : "✗ fail") : "—"));
        tr.appendChild(cell(m ? `${m.goal_conditions_met}/${m.goal_conditions_total}` : "—"));
        tr.appendChild(cell(String(e.steps_taken), "num"));
        const t = document.createElement("time");
        t.dateTime = e.created_at; t.textContent = e.created_at.replace("T", " ").slice(0, 19);
        const tc = document.createElement("td"); tc.appendChild(t); tr.appendChild(tc);
        return tr;
      }));
    } catch (_) { /* the next tick tries again */ }
  }
  setInterval(refresh, 3000);
})();
