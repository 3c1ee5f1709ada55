"""A symbolic plan validator: preconditions and effects of the canonical actions over the ontology.

The state is what the agent holds, where it is (the target of the latest Navigate), which
receptacles are open, what lies in each receptacle, which objects are sliced, which devices are on,
and which objects got heated, cooled or cleaned. `validate(plan)` runs the steps and reports the
first violated precondition; `achieves(plan, goal)` checks the task requirements of a goal on the
final state (X in P, heated / cooled / cleaned when the task asks for it, the lamp on).

Runtime code: the robo model's constrained decoding (model/constrained_decode.py) checks every
reading with it, and the dataset build (training/dataset/) every example.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from robogpt_shared.contracts.plan import Action, PlanStep
from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import OPENABLE, Goal, TaskType

KNIVES = frozenset({"Knife", "ButterKnife"})
# devices switched from where the agent stands, not by walking to them (spec/plan.md)
TOGGLE_SITES = {"Faucet": frozenset({"SinkBasin", "BathtubBasin"}), "StoveKnob": frozenset({"StoveBurner"})}
HEATERS = frozenset({"Microwave", "StoveBurner"})


@dataclass
class WorldState:
    holding: str | None = None
    at: str | None = None
    opened: set[str] = field(default_factory=set)
    contents: dict[str, list[str]] = field(default_factory=dict)
    sliced: set[str] = field(default_factory=set)
    on: set[str] = field(default_factory=set)
    heated: set[str] = field(default_factory=set)
    cooled: set[str] = field(default_factory=set)
    cleaned: set[str] = field(default_factory=set)

    def inside(self, place: str) -> set[str]:
        """Everything in `place`, also inside what is in it (an Egg in the Pan on the burner)."""
        found: set[str] = set()
        todo = list(self.contents.get(place, ()))
        while todo:
            item = todo.pop()
            if item not in found:
                found.add(item)
                todo += self.contents.get(item, ())
        return found


@dataclass(frozen=True)
class Violation:
    index: int
    step: str
    reason: str

    def __str__(self) -> str:
        return f"step {self.index + 1} ({self.step}): {self.reason}"


def _is_toggleable(name: str) -> bool:
    info = load_ontology().objects.get(name)
    return name in TOGGLE_SITES or bool(info and info.toggleable)


def _open_top(name: str) -> bool:
    """A movable receptacle that is openable (the Box) takes and gives objects without Open, as in
    ALFRED's pick_and_place_with_movable_recep plans."""
    info = load_ontology().objects.get(name)
    return bool(info and info.movable_receptacle)


def _apply(state: WorldState, s: PlanStep) -> str | None:
    """Apply one step; the reason it is not allowed, or None."""
    onto = load_ontology()
    a, t = s.action, s.object
    info = onto.objects[t]
    if a is Action.NAVIGATE:
        state.at = t
        return None
    if a is Action.PICKUP:
        if state.holding is not None:
            return f"the hand already holds {state.holding}"
        if not info.pickupable:
            return f"{t} cannot be picked up"
        at = state.at
        if at is None:
            return "pick up before any Navigate"
        from_inside = at != t and t in state.inside(at)
        reachable = (
            at == t
            or (info.parent_type is not None and at == info.parent_type and info.parent_type in state.sliced)
            or from_inside
            or onto.accepts(at, t)
        )
        if not reachable:
            return f"no {t} at {at}"
        if at in OPENABLE and at != t and at not in state.opened and not _open_top(at):
            return f"{at} is closed"
        if from_inside:  # taken back out of a receptacle (or out of what is in it)
            for place in [at, *state.inside(at)]:
                if t in state.contents.get(place, ()):
                    state.contents[place].remove(t)
                    break
        state.holding = t
        return None
    if a is Action.PUT:
        if state.holding != t:
            return f"not holding {t} (holding {state.holding})"
        r = state.at
        if r is not None and r in onto.receptacle_accepts:
            if not onto.accepts(r, t):
                return f"{r} does not accept {t}"
            if r in OPENABLE and r not in state.opened and not _open_top(r):
                return f"{r} is closed"
            state.contents.setdefault(r, []).append(t)
            if r == "Fridge":
                state.cooled.add(t)
        state.holding = None
        return None
    if a in (Action.OPEN, Action.CLOSE):
        if t not in OPENABLE:
            return f"{t} cannot be opened or closed"
        if state.at != t:
            return f"not at {t}"
        if a is Action.OPEN:
            if t in state.opened:
                return f"{t} is already open"
            state.opened.add(t)
        else:
            if t not in state.opened:
                return f"{t} is already closed"
            state.opened.discard(t)
        return None
    if a in (Action.TOGGLE_ON, Action.TOGGLE_OFF):
        if not _is_toggleable(t):
            return f"{t} cannot be switched"
        if state.at != t and state.at not in TOGGLE_SITES.get(t, ()):
            return f"{t} is not in reach from {state.at}"
        if a is Action.TOGGLE_ON:
            if t in state.on:
                return f"{t} is already on"
            if t == "Microwave" and t in state.opened:
                return "the microwave is open"
            state.on.add(t)
            site = "Microwave" if t == "Microwave" else state.at
            if t == "Faucet":
                state.cleaned |= state.inside(site)
            elif site in HEATERS or t == "StoveKnob":
                state.heated |= state.inside(site)
        else:
            if t not in state.on:
                return f"{t} is already off"
            state.on.discard(t)
        return None
    if a is Action.SLICE:
        if not info.sliceable:
            return f"{t} cannot be sliced"
        if state.holding not in KNIVES:
            return "slicing needs a knife in the hand"
        if state.at != t:
            return f"not at {t}"
        state.sliced.add(t)
        return None
    return f"unknown action {a}"


def run(plan: Sequence[PlanStep]) -> tuple[WorldState, Violation | None]:
    state = WorldState()
    for i, s in enumerate(plan):
        reason = _apply(state, s)
        if reason is not None:
            return state, Violation(i, s.text, reason)
    return state, None


def validate(plan: Sequence[PlanStep]) -> Violation | None:
    """The first violated precondition of the plan, or None when every step is allowed."""
    if not plan:
        return Violation(0, "", "the plan is empty")
    return run(plan)[1]


def achieves(plan: Sequence[PlanStep], goal: Goal) -> str | None:
    """Why the plan's final state misses the goal's requirements, or None when it meets them."""
    state, violation = run(plan)
    if violation is not None:
        return str(violation)
    x, t = goal.target, goal.task_type
    if t is TaskType.LOOK_AT_OBJ_IN_LIGHT:
        if state.holding != x:
            return f"{x} is not held under the lamp"
        return None if goal.toggle in state.on else f"{goal.toggle} is not on"
    placed = goal.mrecep if t is TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP else x
    if goal.parent not in state.contents or placed not in state.contents[goal.parent]:
        return f"{placed} is not in {goal.parent}"
    if t is TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP and x not in state.inside(goal.mrecep):
        return f"{x} is not in {goal.mrecep}"
    need = {TaskType.PICK_HEAT_THEN_PLACE: state.heated, TaskType.PICK_COOL_THEN_PLACE: state.cooled,
            TaskType.PICK_CLEAN_THEN_PLACE: state.cleaned}.get(t)
    if need is not None and x not in need:
        return f"{x} was not {t.value.split('_')[1]}ed"
    if goal.repeats > 1 and state.contents[goal.parent].count(placed) < goal.repeats:
        return f"fewer than {goal.repeats} {placed} in {goal.parent}"
    return None
