"""Which ALFRED task type a canonical plan has the shape of (for task-type confusion in evaluation).

Read from the plan alone, so it works for every backend: the washing, heating, cooling and lamp
blocks, a movable receptacle picked up after something was put in it, and repeated placements.
"""

from __future__ import annotations

from collections.abc import Sequence

from robogpt_shared.contracts.plan import Action, PlanStep
from robogpt_shared.plan.expand import TaskType

LAMPS = frozenset({"DeskLamp", "FloorLamp"})
OTHER = "other"


def plan_task_type(plan: Sequence[PlanStep]) -> str:
    """The task type whose template this plan follows, or "other" (empty, compound, unusual)."""
    keys = [(s.action, s.object) for s in plan]
    if not keys:
        return OTHER
    on = {o for a, o in keys if a is Action.TOGGLE_ON}
    # placements, leaving out the knife put down right after slicing (the sliced prefix)
    put_at = [i for i, (a, _) in enumerate(keys) if a is Action.PUT and not (i and keys[i - 1][0] is Action.SLICE)]
    puts = [keys[i][1] for i in put_at]
    if on & LAMPS and not puts:
        return TaskType.LOOK_AT_OBJ_IN_LIGHT.value
    if "Faucet" in on:
        return TaskType.PICK_CLEAN_THEN_PLACE.value
    if "Microwave" in on or "StoveKnob" in on:
        return TaskType.PICK_HEAT_THEN_PLACE.value
    for i in put_at:
        x = keys[i][1]
        if keys[i + 1 : i + 4] == [(Action.CLOSE, "Fridge"), (Action.OPEN, "Fridge"), (Action.PICKUP, x)]:
            return TaskType.PICK_COOL_THEN_PLACE.value
    for i in put_at:
        nxt = keys[i + 1] if i + 1 < len(keys) else None
        if nxt and nxt[0] is Action.PICKUP and nxt[1] != keys[i][1] and nxt[1] in puts:
            return TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP.value  # filled a receptacle, carried it
    if len(puts) == 2 and puts[0] == puts[1]:
        return TaskType.PICK_TWO_OBJ_AND_PLACE.value
    if len(puts) == 1:
        return TaskType.PICK_AND_PLACE_SIMPLE.value
    return OTHER
