"""Constrained decoding: every goal the network writes is one the ontology allows, so every step
of the expanded plan is a valid action on an ontology type.

At each position the task type is read first (END not before one goal, forced after MAX_GOALS);
then the open slots are chosen jointly under the rules: the object is pickupable (sliceable when
sliced; heatable / coolable / cleanable as the task needs), the receptacle accepts it (or accepts
the movable receptacle, which accepts it), a container accepts it, a stove vessel or the bathtub
accepts it. The best-scoring allowed combination whose expansion passes the symbolic validator wins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import Goal, PlanError, TaskType, expand, expand_all
from robogpt_planner.dataset.validator import achieves, validate
from robogpt_planner.model.network import PlannerNet
from robogpt_planner.model.program import (
    BASINS, CONTAINERS, END, HEAT_SOURCES, IGNORE, MAX_GOALS, MRECEPS, SLOTS, TASKS, TOGGLES, VESSELS,
    goal_from_labels, vocab,
)

T = TaskType
TOP_OBJECTS = 8
TOP_TASKS = 3


class NoValidPlan(ValueError):
    """The network's best readings all break a rule (an unknown kind of task, an impossible object)."""


@dataclass(frozen=True)
class Decoded:
    goals: list[Goal]
    steps: list[PlanStep]
    log_prob: float


def _requirement(task: TaskType, x: str) -> bool:
    info = load_ontology().objects.get(x)
    if info is None or not info.pickupable:
        return False
    return {T.PICK_HEAT_THEN_PLACE: info.heatable, T.PICK_COOL_THEN_PLACE: info.coolable,
            T.PICK_CLEAN_THEN_PLACE: info.cleanable}.get(task, True)


def _best(options: list[tuple[float, int]]) -> tuple[float, int] | None:
    return max(options) if options else None


def choose_goal(task: TaskType, lp: dict[str, np.ndarray]) -> tuple[float, dict[str, int], Goal] | None:
    """The best allowed slot values for `task` given the slot log-probabilities of one position."""
    onto, types = load_ontology(), vocab().types
    index = {t: i for i, t in enumerate(types)}
    look = task is T.LOOK_AT_OBJ_IN_LIGHT
    movable = task is T.PICK_AND_PLACE_WITH_MOVABLE_RECEP
    pairs = []
    for o, name in enumerate(types):
        info = onto.objects[name]
        if not info.pickupable:
            continue
        for s in (0, 1):
            if s and (look or not info.sliceable or name.endswith("Sliced")):
                continue
            x = f"{name}Sliced" if s else name
            if x in index and _requirement(task, x):
                pairs.append((float(lp["object"][o] + lp["sliced"][s]), o, s, x))
    pairs.sort(reverse=True)
    results = []
    for score, o, s, x in pairs[:TOP_OBJECTS]:
        row = dict.fromkeys(SLOTS, IGNORE)
        row.update(task=TASKS.index(task.value), object=o, sliced=s)
        containers = [(float(lp["container"][i]), i) for i, c in enumerate(CONTAINERS)
                      if c is None or (not s and onto.accepts(c, x))]
        c_score, row["container"] = _best(containers)
        total = score + c_score
        if look:
            t_score, row["toggle"] = _best([(float(lp["toggle"][i]), i) for i in range(len(TOGGLES))])
            total += t_score
            row["count"] = 0
        else:
            n_score, row["count"] = _best([(float(lp["count"][i]), i) for i in range(len(lp["count"]))])
            total += n_score
            holder = x
            if movable:
                ms = [(float(lp["mrecep"][i]), i) for i, m in enumerate(MRECEPS) if m != types[o] and onto.accepts(m, x)]
                if not ms:
                    continue
                m_score, row["mrecep"] = _best(ms)
                total += m_score
                holder = MRECEPS[row["mrecep"]]
            ps = [(float(lp["parent"][index[p]]), index[p]) for p in onto.receptacle_accepts
                  if p in index and p not in (types[o], holder) and onto.accepts(p, holder)]
            if not ps:
                continue
            p_score, row["parent"] = _best(ps)
            total += p_score
        if task is T.PICK_HEAT_THEN_PLACE:
            h_score, row["heat_source"] = _best([(float(lp["heat_source"][i]), i) for i in range(len(HEAT_SOURCES))])
            total += h_score
            if HEAT_SOURCES[row["heat_source"]] == "StoveBurner":
                vs = [(float(lp["vessel"][i]), i) for i, v in enumerate(VESSELS) if onto.accepts(v, x)]
                if not vs:
                    continue
                v_score, row["vessel"] = _best(vs)
                total += v_score
        if task is T.PICK_CLEAN_THEN_PLACE:
            bs = [(float(lp["basin"][i]), i) for i, b in enumerate(BASINS) if onto.accepts(b, x)]
            if not bs:
                continue
            b_score, row["basin"] = _best(bs)
            total += b_score
        results.append((total, row))
    for total, row in sorted(results, key=lambda r: -r[0]):
        try:
            goal = goal_from_labels(row)
            if achieves(expand(goal), goal) is None:
                return total, row, goal
        except PlanError:
            continue
    return None


@torch.no_grad()
def decode(net: PlannerNet, states: np.ndarray) -> Decoded:
    """The program and plan for one instruction's encoder states [L, 384]."""
    memory = net.memory(torch.from_numpy(np.ascontiguousarray(states, dtype=np.float32))[None])
    pad = torch.zeros(1, states.shape[0], dtype=torch.bool)
    rows: list[list[int]] = [[IGNORE] * len(SLOTS)]
    goals: list[Goal] = []
    total = 0.0
    for t in range(MAX_GOALS + 1):
        logits = net(memory, pad, torch.tensor([rows]))
        lp = {s: torch.log_softmax(logits[s][0, t], -1).numpy() for s in SLOTS}
        order = [int(i) for i in np.argsort(-lp["task"])]
        chosen = None
        for i in order[: TOP_TASKS + 1]:
            name = TASKS[i]
            if name == END:
                if goals:
                    chosen = "end"
                    break
                continue
            if t == MAX_GOALS:
                continue
            found = choose_goal(TaskType(name), lp)
            if found is not None:
                chosen = (float(lp["task"][i]) + found[0], found[1], found[2])
                break
        if chosen is None:
            if goals:
                break
            raise NoValidPlan("no reading of the instruction gives an allowed goal")
        if chosen == "end":
            total += float(lp["task"][TASKS.index(END)])
            break
        score, row, goal = chosen
        total += score
        goals.append(goal)
        rows.append([row[s] for s in SLOTS])
    steps = expand_all(goals)
    violation = validate(steps)
    if violation is not None:
        raise NoValidPlan(f"the plan breaks a rule at {violation}")
    return Decoded(goals, steps, total)
