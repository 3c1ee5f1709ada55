"""Constrained decoding: every goal the network writes is one the ontology allows, so every step
of the expanded plan is a valid action on an ontology type.

At each position the task type is read first (END not before one goal, forced after MAX_GOALS);
then the open slots are chosen jointly under the rules: the object is pickupable (sliceable when
sliced; heatable / coolable / cleanable as the task needs), the receptacle accepts it (or accepts
the movable receptacle, which accepts it), a container accepts it, a stove vessel or the bathtub
accepts it. The best-scoring allowed combination whose expansion passes the symbolic validator wins.
"""

from __future__ import annotations

from collections.abc import Generator, Sequence
from dataclasses import dataclass, field
from functools import cache

import numpy as np
import torch
from robogpt_planner.model.network import PlannerNet
from robogpt_planner.model.program import (
    BASINS,
    CONTAINERS,
    END,
    HEAT_SOURCES,
    IGNORE,
    MAX_GOALS,
    MRECEPS,
    SLOTS,
    TASKS,
    VESSELS,
    goal_from_labels,
    vocab,
)
from robogpt_planner.plan_validator import achieves, validate
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import Goal, PlanError, TaskType, expand, expand_all

T = TaskType
TOP_OBJECTS = 8
TOP_TASKS = 3
JOINT_TASKS = False  # pick the task by task + slot score, not by task score alone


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


@cache
def _pairs(task: TaskType) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """The (object index, sliced, carried type X) choices the rules allow for a task."""
    onto, types = load_ontology(), vocab().types
    known = set(types)
    objs, sliced, xs = [], [], []
    for o, name in enumerate(types):
        info = onto.objects[name]
        if not info.pickupable:
            continue
        for s in (0, 1):
            if s and (task is T.LOOK_AT_OBJ_IN_LIGHT or not info.sliceable or name.endswith("Sliced")):
                continue
            x = f"{name}Sliced" if s else name
            if x in known and _requirement(task, x):
                objs.append(o)
                sliced.append(s)
                xs.append(x)
    return np.array(objs), np.array(sliced), tuple(xs)


@cache
def _allowed(slot: str, holder: str, exclude: tuple[str, ...] = ()) -> np.ndarray:
    """Indices of the values of `slot` that may hold `holder` (containers, movable receptacles,
    receptacles, vessels, basins)."""
    onto, types = load_ontology(), vocab().types
    choices = {"container": CONTAINERS, "mrecep": MRECEPS, "vessel": VESSELS, "basin": BASINS}.get(slot)
    if slot == "parent":
        return np.array([i for i, p in enumerate(types) if p in onto.receptacle_accepts
                         and p not in exclude and onto.accepts(p, holder)], dtype=np.int64)
    return np.array([i for i, c in enumerate(choices) if (c is None and slot == "container")
                     or (c is not None and c not in exclude and onto.accepts(c, holder))], dtype=np.int64)


def _pick(lp: np.ndarray, allowed: np.ndarray | None = None) -> tuple[float, int] | None:
    if allowed is None:
        i = int(np.argmax(lp))
        return float(lp[i]), i
    if allowed.size == 0:
        return None
    i = int(allowed[np.argmax(lp[allowed])])
    return float(lp[i]), i


def choose_goal(task: TaskType, lp: dict[str, np.ndarray], avoid: Goal | None = None,
                plain: bool = False) -> tuple[float, dict[str, int], Goal] | None:
    """The best allowed slot values for `task` given the slot log-probabilities of one position;
    `avoid` (the goal before) is never repeated: repeating a goal is written as a count. `plain`:
    only a plain ALFRED goal (`alfred_like`): the task's own count, no closed container, the
    microwave, the sink."""
    only = np.array([0])
    types = vocab().types
    look = task is T.LOOK_AT_OBJ_IN_LIGHT
    movable = task is T.PICK_AND_PLACE_WITH_MOVABLE_RECEP
    objs, sliced, xs = _pairs(task)
    scores = lp["object"][objs] + lp["sliced"][sliced]
    top = np.argsort(-scores)[:TOP_OBJECTS]
    results = []
    for k in top:
        o, s, x = int(objs[k]), int(sliced[k]), xs[k]
        row = dict.fromkeys(SLOTS, IGNORE)
        row.update(task=TASKS.index(task.value), object=o, sliced=s)
        total = float(scores[k])
        picks = [("container", _allowed("container", x) if not (s or plain) else only)]
        if look:
            picks.append(("toggle", None))
        else:
            picks.append(("count", np.array([int(task is T.PICK_TWO_OBJ_AND_PLACE)]) if plain else None))
            holder = x
            if movable:
                m = _pick(lp["mrecep"], _allowed("mrecep", x, (types[o],)))
                if m is None:
                    continue
                total += m[0]
                row["mrecep"] = m[1]
                holder = MRECEPS[m[1]]
            picks.append(("parent", _allowed("parent", holder, (types[o], holder))))
        if task is T.PICK_HEAT_THEN_PLACE:
            picks.append(("heat_source", only if plain else None))
        if task is T.PICK_CLEAN_THEN_PLACE:
            picks.append(("basin", only if plain else _allowed("basin", x)))
        ok = True
        for slot, allowed in picks:
            got = _pick(lp[slot], allowed)
            if got is None:
                ok = False
                break
            total += got[0]
            row[slot] = got[1]
        if ok and task is T.PICK_HEAT_THEN_PLACE and HEAT_SOURCES[row["heat_source"]] == "StoveBurner":
            got = _pick(lp["vessel"], _allowed("vessel", x))
            ok = got is not None
            if ok:
                total += got[0]
                row["vessel"] = got[1]
        if look:
            row["count"] = 0
        if ok:
            results.append((total, row))
    for total, row in sorted(results, key=lambda r: -r[0]):
        try:
            goal = goal_from_labels(row)
            if goal != avoid and achieves(expand(goal), goal) is None:
                return total, row, goal
        except PlanError:
            continue
    return None


def fuse(lp: dict[str, np.ndarray], prior: dict[str, np.ndarray], alpha: float) -> dict[str, np.ndarray]:
    """The decoder's slot log-probabilities mixed with the prior's (log-linear, weight `alpha` on
    the prior), renormalised per slot; where the prior has no opinion (NaN) the decoder's stands."""
    out = dict(lp)
    for s, p in prior.items():
        mixed = np.where(np.isnan(p), lp[s], (1.0 - alpha) * lp[s] + alpha * p)
        out[s] = mixed - np.logaddexp.reduce(mixed)
    return out


def alfred_like(out: Decoded) -> bool:
    """One plain ALFRED goal: no count, no closed container, the default heat source and basin."""
    if len(out.goals) != 1:
        return False
    g = out.goals[0]
    return g.count is None and g.container is None and g.heat_source == "Microwave" and g.basin == "SinkBasin"


def decode(net: PlannerNet, states: np.ndarray, prior: dict[str, np.ndarray] | None = None,
           alpha: float = 0.0) -> Decoded:
    """The program and plan for one instruction's encoder states [L, 384].

    `prior` (log-probabilities of the first goal's ALFRED slots: the slot reader's and/or the
    template's, `model/fusion.py`) is fused at the first position with weight `alpha`, but only
    where the decoder alone reads one plain ALFRED goal, and the fused reading is one plain goal:
    the readers know ALFRED's single tasks, not counts, closed containers or several goals."""
    out = decode_batch(net, [states], [prior], [alpha])[0]
    if isinstance(out, NoValidPlan):
        raise out
    return out


def joined(readings: Sequence[Decoded | NoValidPlan]) -> Decoded:
    """The readings of consecutive clauses as one program; NoValidPlan when a clause has no valid
    reading or, done one after the other, their plans break a rule."""
    for r in readings:
        if isinstance(r, NoValidPlan):
            raise r
    goals = [g for r in readings for g in r.goals]
    steps = expand_all(goals)
    violation = validate(steps)
    if violation is not None:
        raise NoValidPlan(f"the plan breaks a rule at {violation}")
    return Decoded(goals, steps, sum(r.log_prob for r in readings))


@torch.inference_mode()
def decode_batch(net: PlannerNet, states: Sequence[np.ndarray], priors: Sequence[dict[str, np.ndarray] | None],
                 alphas: Sequence[float], one_goal: Sequence[bool] | None = None) -> list[Decoded | NoValidPlan]:
    """`decode` for many inputs: the plain readings step through their goals together, one network
    pass per position for all of them; the fused readings then reuse those positions. `one_goal[i]`:
    the instruction is known to hold one plain goal (its goal text, read alone, says so), so the
    prior is fused even where this reading is a program."""
    n, width = len(states), max(len(x) for x in states)
    padded = np.zeros((n, width, states[0].shape[1]), np.float32)
    pad = torch.ones(n, width, dtype=torch.bool)
    for i, x in enumerate(states):
        padded[i, :len(x)] = x
        pad[i, :len(x)] = False
    keys, values = net.memory(torch.from_numpy(padded))
    table = net.type_table()
    positions = [_Positions(net, (keys[i:i + 1], values[i:i + 1]), pad[i:i + 1], table) for i in range(n)]
    plain: list[Decoded | NoValidPlan | None] = [None] * n
    readings = {i: _reading() for i in range(n)}
    asked = {i: next(g) for i, g in readings.items()}
    while asked:
        idx = sorted(asked)
        rows = torch.tensor([asked[i] for i in idx])  # every reading is at the same position
        logits = net((keys[idx], values[idx]), pad[idx], rows, table)
        t = rows.shape[1] - 1
        for k, i in enumerate(idx):
            lp = {s: torch.log_softmax(logits[s][k, t], -1).numpy() for s in SLOTS}
            positions[i].seen[tuple(map(tuple, asked[i]))] = lp
            try:
                asked[i] = readings[i].send(lp)
            except StopIteration as done:
                plain[i], _ = done.value, asked.pop(i)
            except NoValidPlan as exc:
                plain[i], _ = exc, asked.pop(i)
    out: list[Decoded | NoValidPlan] = []
    for i in range(n):
        p = plain[i]
        known = (one_goal is not None and one_goal[i]) or (not isinstance(p, NoValidPlan) and alfred_like(p))
        if priors[i] is None or alphas[i] <= 0 or not known:
            out.append(p)
            continue
        try:  # the decoder read one plain goal: the fused reading rewrites it as one plain goal
            out.append(_drive(_reading(priors[i], alphas[i], plain=True), positions[i]))
        except NoValidPlan:
            out.append(p)
    return out


@torch.inference_mode()
def read_once(net: PlannerNet, states: np.ndarray, prior: dict[str, np.ndarray] | None = None,
              alpha: float = 0.0) -> Decoded:
    """One constrained reading with the prior fused as given, no fallback: what `decode` chooses from."""
    keys, values = net.memory(torch.from_numpy(np.ascontiguousarray(states, dtype=np.float32))[None])
    positions = _Positions(net, (keys, values), torch.zeros(1, states.shape[0], dtype=torch.bool), net.type_table())
    return _drive(_reading(prior, alpha), positions)


@dataclass
class _Positions:
    """The decoder's slot log-probabilities at the last position of a goal prefix, computed once
    per prefix: the fused reading re-reads the plain reading's prefixes for free."""

    net: PlannerNet
    memory: tuple
    pad: torch.Tensor
    table: torch.Tensor
    seen: dict = field(default_factory=dict)

    @torch.inference_mode()
    def __call__(self, rows: list[list[int]]) -> dict[str, np.ndarray]:
        key = tuple(map(tuple, rows))
        if key not in self.seen:
            logits = self.net(self.memory, self.pad, torch.tensor([rows]), self.table)
            t = len(rows) - 1
            self.seen[key] = {s: torch.log_softmax(logits[s][0, t], -1).numpy() for s in SLOTS}
        return self.seen[key]


def _drive(reading: Generator, positions: _Positions) -> Decoded:
    """Run one reading to its end, answering its positions."""
    rows = next(reading)
    while True:
        try:
            rows = reading.send(positions(rows))
        except StopIteration as done:
            return done.value


def _reading(prior: dict[str, np.ndarray] | None = None, alpha: float = 0.0, plain: bool = False) -> Generator:
    """One constrained reading, goal by goal (`plain`: one plain ALFRED goal): yields the goal
    prefix (rows) whose slot log-probabilities it needs next and is sent them; returns the
    Decoded (raises NoValidPlan)."""
    limit = 1 if plain else MAX_GOALS
    rows: list[list[int]] = [[IGNORE] * len(SLOTS)]
    goals: list[Goal] = []
    total = 0.0
    for t in range(limit + 1):
        lp = yield [list(r) for r in rows]
        if t == 0 and prior is not None and alpha > 0:
            lp = fuse(lp, prior, alpha)
        order = [int(i) for i in np.argsort(-lp["task"])]
        chosen, candidates = None, []
        for i in order[: TOP_TASKS + 1]:
            name = TASKS[i]
            if name == END:
                if goals and not candidates:
                    chosen = "end"
                    break
                continue
            if t == limit:
                continue
            found = choose_goal(TaskType(name), lp, goals[-1] if goals else None, plain)
            if found is not None:
                candidates.append((float(lp["task"][i]) + found[0], found[1], found[2]))
                if not JOINT_TASKS:
                    break
        if chosen is None and candidates:
            chosen = max(candidates, key=lambda c: c[0])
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
