"""What perception errors cost the agent: an episode run with ground-truth perception beside the same
episode run with a learned one, read from their step records (results.jsonl rows).

Three kinds of error, each seen where it acts:
- **missed object**: the learned map never confirms what the plan needs, so the agent searches or
  Re-Plan substitutes: the episode ends `target_not_found`, or it re-plans more than the gt run did;
- **wrong type**: the agent interacts with an object whose type is not the one its plan step names
  (nor Re-Plan's substitute): a segmentation error sent it there;
- **depth / map**: the map is wrong where the agent walks: its moves fail (blocked) more often than
  in the gt run, or it interacts from where the object is out of reach or out of view.

An episode that succeeds with gt perception and fails with the learned one is **lost to
perception**; it is put down to the first of these its learned run shows, in the order above, or to
`other`; one whose learned run crashed before acting (a missing model, say) to `not_run`.
"""

from __future__ import annotations

from typing import Any

from robogpt_shared.ontology import load_ontology

INTERACTIONS = frozenset({"PickupObject", "PutObject", "OpenObject", "CloseObject", "ToggleObjectOn",
                          "ToggleObjectOff", "SliceObject"})
MOVES = frozenset({"MoveAhead", "MoveBack", "MoveLeft", "MoveRight"})
REACH_WORDS = ("too far", "not visible", "out of reach", "not in view", "cannot see", "not interactable")
CAUSES = ("not_run", "missed_object", "wrong_type", "depth_map", "other")


def object_type(object_id: str) -> str:
    """The type an ALFRED object id names: `Apple|…|AppleSliced_0` is an AppleSliced, `Sink|…|SinkBasin`
    a SinkBasin, `Mug|+0.1|…` a Mug."""
    parts = object_id.split("|")
    last = parts[-1].split("_", 1)[0]
    return last if len(parts) > 1 and last.isalpha() else parts[0]


def _expected(row: dict[str, Any], plan_step: int | None, action: str) -> set[str] | None:
    """The types an interaction of plan step `plan_step` may act on: the step's object (Re-Plan's
    substitutes too), or for a Put the receptacle, the target of the plan's last Navigate before it.
    None where it cannot be said, or where the step is a Navigate (opening containers to look in)."""
    plan = [p.split(" ", 1) for p in row.get("plan") or []]
    if plan_step is None or not 0 <= plan_step < len(plan) or len(plan[plan_step]) < 2:
        return None
    verb, want = plan[plan_step]
    if verb == "Navigate":
        return None
    if action == "PutObject":  # into the receptacle walked to; after a Slice there, anywhere near it
        want = next((obj for v, obj in reversed(plan[:plan_step]) if v == "Navigate"), None)
        info = load_ontology().objects.get(want or "")
        if info is None or not info.receptacle:
            return None
    want = want.replace(" ", "")
    subs = {r.get("replacement") for r in row.get("replan_records", []) if r.get("target") == want}
    return {want, *(s for s in subs if s)}


def episode_errors(row: dict[str, Any]) -> dict[str, int]:
    """Counts of each kind of perception error in one episode's steps."""
    wrong = moves_failed = reach = 0
    for step in row.get("steps", []):
        action, object_id, success, plan_step, *_, error = step
        if action in MOVES and not success:
            moves_failed += 1
        if action in INTERACTIONS and object_id:
            expected = _expected(row, plan_step, action)
            if expected is not None and object_type(object_id) not in expected:
                wrong += 1
            if not success and error and any(w in error.lower() for w in REACH_WORDS):
                reach += 1
    return {"wrong_type": wrong, "moves_failed": moves_failed, "out_of_reach": reach,
            "replans": row.get("replans", 0), "target_not_found": int(row.get("failure") == "target_not_found")}


def _cause(learned: dict[str, int], gt: dict[str, int]) -> str:
    if learned["target_not_found"] or learned["replans"] > gt["replans"]:
        return "missed_object"
    if learned["wrong_type"]:
        return "wrong_type"
    if learned["moves_failed"] > gt["moves_failed"] or learned["out_of_reach"] > gt["out_of_reach"]:
        return "depth_map"
    return "other"


def perception_cost(rows: list[dict[str, Any]], gt: str, learned: str) -> dict[str, Any]:
    """The two ablations' episodes side by side (the keys both ran): SR of each, the episodes lost to
    perception by cause (and those it won), and each kind of error per episode in both."""
    by = {ab: {r["key"]: r for r in rows if r["ablation"] == ab} for ab in (gt, learned)}
    keys = sorted(by[gt].keys() & by[learned].keys())
    lost = dict.fromkeys(CAUSES, 0)
    won = 0
    totals = {ab: dict.fromkeys(("wrong_type", "moves_failed", "out_of_reach", "replans", "target_not_found"), 0)
              for ab in (gt, learned)}
    for key in keys:
        g, m = by[gt][key], by[learned][key]
        eg, em = episode_errors(g), episode_errors(m)
        for ab, e in ((gt, eg), (learned, em)):
            for k, v in e.items():
                totals[ab][k] += v
        g_ok, m_ok = _success(g), _success(m)
        if g_ok and not m_ok:
            lost["not_run" if m.get("not_run") else _cause(em, eg)] += 1
        elif m_ok and not g_ok:
            won += 1
    n = len(keys)
    return {"n": n, "gt": gt, "learned": learned,
            "sr": {ab: (sum(_success(by[ab][k]) for k in keys) / n if n else None) for ab in (gt, learned)},
            "lost_to_perception": lost, "won_by_perception": won,
            "per_episode": {ab: {k: (v / n if n else 0.0) for k, v in t.items()} for ab, t in totals.items()}}


def _success(row: dict[str, Any]) -> bool:
    return bool((row.get("metrics") or {}).get("success"))


def markdown(cost: dict[str, Any]) -> str:
    gt, learned, n = cost["gt"], cost["learned"], cost["n"]
    if not n:
        return ""
    sr = cost["sr"]
    lines = [f"What perception errors cost: `{learned}` against `{gt}` on the same {n} episodes "
             f"(SR {100 * sr[gt]:.1f} % with gt perception, {100 * sr[learned]:.1f} % learned).", "",
             f"Episodes lost to perception (gt succeeded, learned failed): {sum(cost['lost_to_perception'].values())}; "
             f"won (the other way round): {cost['won_by_perception']}.", "",
             "| first error in the learned run | episodes lost |", "|---|---|"]
    lines += [f"| {c.replace('_', ' ')} | {k} |" for c, k in cost["lost_to_perception"].items()]
    lines += ["", f"| per episode | {gt} | {learned} |", "|---|---|---|"]
    names = {"wrong_type": "interactions with the wrong type", "moves_failed": "failed moves",
             "out_of_reach": "interactions out of reach or view", "replans": "re-plans",
             "target_not_found": "ended target_not_found"}
    for k, label in names.items():
        lines.append(f"| {label} | {cost['per_episode'][gt][k]:.2f} | {cost['per_episode'][learned][k]:.2f} |")
    return "\n".join(lines)
