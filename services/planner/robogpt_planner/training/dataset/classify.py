"""Template feedback, step one: which goals does a plan carry out? (plan → goals)

`parse_goals(plan)` cuts the plan, left to right, into segments that are each exactly the expansion
of one goal (robogpt_shared.plan.expand), trying the goals that the segment's own types allow,
longest match first. It returns None when some part of the plan is no goal's expansion.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from itertools import product

from robogpt_shared.contracts.plan import Action, PlanStep
from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import Goal, PlanError, TaskType, expand

from robogpt_planner.model.program import CONTAINERS, MAX_COUNT, MRECEPS

T = TaskType
WINDOW = 60


def _keys(steps: Sequence[PlanStep]) -> list[tuple[str, str]]:
    return [(s.action.value, s.object) for s in steps]


def _candidates(segment: Sequence[PlanStep]) -> list[Goal]:
    onto = load_ontology()
    picked = [s.object for s in segment if s.action is Action.PICKUP]
    navigated = {s.object for s in segment if s.action is Action.NAVIGATE}
    if not picked:
        return []
    first = picked[0]
    objects = {first}
    if first == "Knife" and len(picked) > 1 and picked[1].endswith("Sliced"):
        objects = {picked[1].removesuffix("Sliced")}
    parents = [r for r in navigated if r in onto.receptacle_accepts] or [None]
    lamps = [lamp for lamp in ("DeskLamp", "FloorLamp") if lamp in navigated] or [None]
    containers = [c for c in CONTAINERS if c is None or c in navigated]
    mreceps = [m for m in MRECEPS if m in navigated] or [None]
    out = []
    for o in objects:
        sliced_options = (True, False) if onto.objects.get(o) and onto.objects[o].sliceable else (False,)
        for sliced, task in product(sliced_options, T):
            if task is T.LOOK_AT_OBJ_IN_LIGHT:
                out += [Goal(task, o, sliced=sliced, toggle=lamp) for lamp in lamps if lamp]
                continue
            ms = mreceps if task is T.PICK_AND_PLACE_WITH_MOVABLE_RECEP else [None]
            for p, m, c in product(parents, ms, containers):
                if p is None or (task is T.PICK_AND_PLACE_WITH_MOVABLE_RECEP and m is None):
                    continue
                base = Goal(task, o, parent=p, mrecep=m, sliced=sliced, container=c)
                variants = [base]
                if task is T.PICK_HEAT_THEN_PLACE:
                    variants += [Goal(task, o, parent=p, sliced=sliced, container=c, heat_source="StoveBurner",
                                      vessel=v) for v in ("Pan", "Pot")]
                if task is T.PICK_CLEAN_THEN_PLACE:
                    variants.append(Goal(task, o, parent=p, sliced=sliced, container=c, basin="BathtubBasin"))
                for g in variants:
                    out += [g] + [replace(g, count=n) for n in range(2, MAX_COUNT + 1)]
    return out


def parse_goals(plan: Sequence[PlanStep]) -> list[Goal] | None:
    """The goals whose expansions, concatenated, are exactly `plan`; None if there are none."""
    keys = _keys(plan)
    goals: list[Goal] = []
    i = 0
    while i < len(keys):
        best: tuple[int, Goal] | None = None
        segment = plan[i : i + WINDOW]
        for g in _candidates(segment):
            try:
                steps = _keys(expand(g))
            except (PlanError, ValueError):  # e.g. a sliced type the ontology does not have
                continue
            if keys[i : i + len(steps)] == steps and (best is None or len(steps) > best[0]):
                best = (len(steps), g)
        if best is None:
            return None
        goals.append(best[1])
        i += best[0]
    return goals or None


def category_of(goals: Sequence[Goal], n_steps: int) -> str:
    """The dataset category a parsed plan falls in."""
    if n_steps >= 25 and len(goals) >= 3:
        return "long"
    if len(goals) > 1:
        return "compound"
    g = goals[0]
    if g.container:
        return "hidden"
    if g.heat_source != "Microwave" or g.basin != "SinkBasin" or (g.object.endswith("Sliced") and not g.sliced):
        return "prefix"
    if g.repeats >= 3:
        return "quantity"
    return g.task_type.value
