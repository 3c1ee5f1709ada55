"""Templated examples for the task categories ALFRED does not have, over real scene contents.

Each generator draws a floor plan, picks objects and receptacles that the scene really holds
(ontology `scene_object_types`) and that ALFRED's receptacle rules allow (`receptacle_accepts`),
builds the goals, and renders an instruction from the clauses in `goal_wording`. Categories:
quantity (3-5 objects), hidden (object in a closed container), prefix (environment context that
changes the plan), compound (2-3 goals), long (25+ steps), and `ontology` (single goals over every
pickupable type, including the ones ALFRED never used).
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import replace

from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import Goal, PlanError, TaskType, expand_all

from robogpt_planner.model.program import CONTAINERS, MRECEPS
from robogpt_planner.training.dataset import goal_wording as P
from robogpt_planner.training.dataset.goal_wording import say

T = TaskType
CATEGORIES = ("quantity", "hidden", "prefix", "compound", "long", "ontology")
SINGLE_TYPES = (T.PICK_AND_PLACE_SIMPLE, T.LOOK_AT_OBJ_IN_LIGHT, T.PICK_CLEAN_THEN_PLACE, T.PICK_HEAT_THEN_PLACE,
                T.PICK_COOL_THEN_PLACE, T.PICK_TWO_OBJ_AND_PLACE, T.PICK_AND_PLACE_WITH_MOVABLE_RECEP)


class Scenes:
    """Floor plans and what each holds, split into pickupable objects and receptacles."""

    def __init__(self) -> None:
        onto = load_ontology()
        self.onto = onto
        self.plans = sorted(onto.scene_object_types, key=int)
        self.types = {fp: frozenset(ts) for fp, ts in onto.scene_object_types.items()}

    def draw(self, rng: random.Random, needs: tuple[str, ...] = ()) -> frozenset[str]:
        for _ in range(50):
            types = self.types[rng.choice(self.plans)]
            if all(n in types for n in needs):
                return types
        raise LookupError(f"no floor plan has {needs}")


def _ok_object(onto, task: TaskType, x: str) -> bool:
    info = onto.objects.get(x)
    if info is None or not info.pickupable:
        return False
    return {T.PICK_HEAT_THEN_PLACE: info.heatable, T.PICK_COOL_THEN_PLACE: info.coolable,
            T.PICK_CLEAN_THEN_PLACE: info.cleanable}.get(task, True)


def sample_goal(scenes: Scenes, rng: random.Random, task: TaskType, scene: frozenset[str] | None = None,
                *, sliced: bool = False, presliced: bool = False, count: int | None = None,
                hidden: bool = False, stove: bool = False, bathtub: bool = False,
                any_object: bool = False) -> Goal | None:
    """A goal of `task` whose every type is in the scene (or anywhere in the ontology with
    `any_object`) and allowed by the receptacle rules; None when the draw does not fit."""
    onto = scenes.onto
    pool = frozenset(onto.objects) if any_object or scene is None else scene
    needs = {T.PICK_HEAT_THEN_PLACE: "StoveBurner" if stove else "Microwave", T.PICK_COOL_THEN_PLACE: "Fridge",
             T.PICK_CLEAN_THEN_PLACE: "BathtubBasin" if bathtub else "SinkBasin"}.get(task)
    if needs and scene is not None and needs not in scene and not any_object:
        return None
    bases = sorted(t for t in pool if _ok_object(onto, task, t) and not t.endswith("Sliced"))
    if sliced or presliced:
        bases = [b for b in bases if onto.objects[b].sliceable]
    if not bases:
        return None
    obj = rng.choice(bases)
    x = f"{obj}Sliced" if sliced or presliced else obj
    if not _ok_object(onto, task, x):
        return None
    goal = Goal(task_type=task, object=x if presliced else obj, sliced=sliced, count=count)
    if task is T.LOOK_AT_OBJ_IN_LIGHT:
        lamps = [lamp for lamp in ("DeskLamp", "FloorLamp") if lamp in pool] or ["DeskLamp", "FloorLamp"]
        return replace(goal, toggle=rng.choice(lamps), count=None)
    recs = sorted(r for r in pool if r in onto.receptacle_accepts and r not in ("Microwave",) or r == "Microwave")
    if task is T.PICK_AND_PLACE_WITH_MOVABLE_RECEP:
        ms = [m for m in MRECEPS if m in pool and m != obj and onto.accepts(m, x)]
        if not ms:
            return None
        m = rng.choice(ms)
        parents = [r for r in recs if r != m and onto.accepts(r, m) and r not in MRECEPS]
        goal = replace(goal, mrecep=m)
    else:
        parents = [r for r in recs if r != obj and onto.accepts(r, x)]
        if task is T.PICK_HEAT_THEN_PLACE:
            parents = [r for r in parents if r != "Microwave"]
        if task is T.PICK_COOL_THEN_PLACE:
            parents = [r for r in parents if r != "Fridge"]
    if not parents:
        return None
    goal = replace(goal, parent=rng.choice(parents))
    if hidden:
        cs = [c for c in CONTAINERS if c and c in pool and c not in (goal.parent, goal.mrecep) and onto.accepts(c, x)]
        if task is T.PICK_COOL_THEN_PLACE:
            cs = [c for c in cs if c != "Fridge"]
        if task is T.PICK_HEAT_THEN_PLACE:
            cs = [c for c in cs if c != "Microwave"]
        if not cs:
            return None
        goal = replace(goal, container=rng.choice(cs))
    if stove:
        vessels = [v for v in ("Pan", "Pot") if onto.accepts(v, x)]
        if not vessels:
            return None
        goal = replace(goal, heat_source="StoveBurner", vessel=rng.choice(vessels))
    if bathtub:
        if not onto.accepts("BathtubBasin", x):
            return None
        goal = replace(goal, basin="BathtubBasin")
    return goal


def sentence(text: str) -> str:
    text = text.strip()
    return text[:1].upper() + text[1:] + ("" if text.endswith((".", "!", "?")) else ".")


def _retry(make: Callable[[], tuple[str, list[Goal]] | None], tries: int = 300) -> tuple[str, list[Goal]]:
    for _ in range(tries):
        try:
            out = make()
        except (LookupError, PlanError):
            out = None
        if out is not None:
            return out
    raise LookupError("no example could be drawn")


def quantity(scenes: Scenes, rng: random.Random) -> tuple[str, list[Goal]]:
    def make():
        n = rng.choice((3, 3, 4, 4, 5))
        task = T.PICK_TWO_OBJ_AND_PLACE if rng.random() < 0.8 else rng.choice(
            (T.PICK_CLEAN_THEN_PLACE, T.PICK_HEAT_THEN_PLACE, T.PICK_COOL_THEN_PLACE))
        g = sample_goal(scenes, rng, task, scenes.draw(rng), count=n)
        return (sentence(P.clause(g, rng)), [g]) if g else None
    return _retry(make)


def hidden(scenes: Scenes, rng: random.Random) -> tuple[str, list[Goal]]:
    def make():
        task = rng.choice((T.PICK_AND_PLACE_SIMPLE, T.PICK_AND_PLACE_SIMPLE, T.PICK_HEAT_THEN_PLACE,
                           T.PICK_COOL_THEN_PLACE, T.PICK_CLEAN_THEN_PLACE, T.PICK_AND_PLACE_WITH_MOVABLE_RECEP))
        g = sample_goal(scenes, rng, task, scenes.draw(rng), hidden=True)
        if g is None:
            return None
        x, c = say(g.object, rng), say(g.container, rng)
        closed = P.pick(rng, ("closed ", "", "", "shut "))
        if rng.random() < 0.4:
            intro = P.pick(rng, (f"There's a {x} inside the {closed}{c}", f"The {x} is in the {closed}{c}",
                                 f"The {x} is locked up in the {c}", f"A {x} was left in the {closed}{c}",
                                 f"You'll find the {x} stored in the {c}"))
            treat = P.treatment(g, "it", rng)
            get = P.pick(rng, ("take it out", "get it out", "grab it", "take it out of there"))
            end = P.place_part(g, "it", rng)
            body = f"{get}, {treat}, and {end}" if treat else f"{get} and {end}"
            return f"{intro}{P.pick(rng, ('. ', ' - ', '; '))}{sentence(body) if rng.random() < 0.5 else body + '.'}", [g]
        return sentence(P.clause(g, rng)), [g]
    return _retry(make)


STOVE_CONTEXT = ("The microwave is broken", "There is no microwave", "The microwave doesn't work",
                 "The microwave is out of order", "There's no microwave in this kitchen", "Microwave's broken")
SINK_CONTEXT = ("The bathroom has no sink", "There is no sink here", "The sink is broken",
                "There's no sink in this room", "This bathroom doesn't have a sink")
FLOOR_CONTEXT = ("This room has no desk lamp, just a tall floor lamp", "There is no desk lamp, only a floor lamp",
                 "The only lamp here is a floor lamp", "The desk lamp is broken, but there is a floor lamp")
DESK_CONTEXT = ("There is no floor lamp, only a desk lamp", "The floor lamp is broken; use the desk lamp",
                "The only lamp in the room is on the desk")
NEUTRAL_CONTEXT = ("There is a microwave next to the fridge", "The sink is clean", "The lights are off",
                   "The room is a bit messy", "You are standing in the middle of the room", "The fridge is full")


def prefix(scenes: Scenes, rng: random.Random) -> tuple[str, list[Goal]]:
    def make():
        kind = rng.choice(("stove", "stove", "bathtub", "floor", "desk", "presliced", "presliced", "neutral"))
        scene = scenes.draw(rng)
        if kind == "stove":
            g = sample_goal(scenes, rng, T.PICK_HEAT_THEN_PLACE, scene | {"StoveBurner"}, stove=True)
            ctx = P.pick(rng, STOVE_CONTEXT) + P.pick(rng, (", so use the stove", ". Use the stove instead", "", ""))
        elif kind == "bathtub":
            g = sample_goal(scenes, rng, T.PICK_CLEAN_THEN_PLACE, scene | {"BathtubBasin"}, bathtub=True)
            ctx = P.pick(rng, SINK_CONTEXT)
        elif kind in ("floor", "desk"):
            g = sample_goal(scenes, rng, T.LOOK_AT_OBJ_IN_LIGHT, scene)
            lamp = "FloorLamp" if kind == "floor" else "DeskLamp"
            g = replace(g, toggle=lamp) if g else None
            ctx = P.pick(rng, FLOOR_CONTEXT if kind == "floor" else DESK_CONTEXT)
            if g is not None and rng.random() < 0.6:  # the clause then only says "the lamp"
                noun = P.thing(g.object, rng)
                return f"{ctx}. {sentence(P.pick(rng, (f'look at {noun} under it', f'examine {noun} by its light', f'pick up {noun} and turn the lamp on', f'take a look at {noun} under the lamp')))}", [g]
        elif kind == "presliced":
            task = rng.choice((T.PICK_AND_PLACE_SIMPLE, T.PICK_AND_PLACE_SIMPLE, T.PICK_HEAT_THEN_PLACE,
                               T.PICK_COOL_THEN_PLACE, T.PICK_CLEAN_THEN_PLACE))
            g = sample_goal(scenes, rng, task, scene, presliced=True)
            if g is None:
                return None
            base = say(g.object.removesuffix("Sliced"), rng, plain_share=0.8)
            ctx = P.pick(rng, (f"The {base} on the counter has already been cut into slices", f"The {base} is already sliced",
                               f"Someone already sliced the {base}", f"There are slices of {base} on the counter"))
            treat = P.treatment(g, "it", rng)
            end = P.place_part(g, "it", rng)
            one = P.pick(rng, ("take one slice", "grab a slice", "pick up a piece", "take a slice"))
            body = f"{one}, {treat}, and {end}" if treat else f"{one} and {end}"
            if not treat and rng.random() < 0.5:
                body = f"{P.pick(rng, P.PUT)} one slice {P.prep(g.parent, rng)} {P.recep(g.parent, rng)}"
            return f"{ctx}. {sentence(body)}", [g]
        else:
            task = rng.choice(SINGLE_TYPES)
            g = sample_goal(scenes, rng, task, scene)
            ctx = P.pick(rng, NEUTRAL_CONTEXT)
        if g is None:
            return None
        clause = P.clause(g, rng)
        if kind == "stove" and rng.random() < 0.5:
            v = say(g.vessel, rng)
            clause = f"{P.pick(rng, ('fry', 'cook', 'heat'))} {P.thing(g.object, rng)} in the {v} and {P.place_part(g, 'it', rng)}"
        return f"{ctx}{P.pick(rng, ('. ', ': ', '; '))}{sentence(clause) if rng.random() < 0.6 else clause + '.'}", [g]
    return _retry(make)


def _any_goal(scenes: Scenes, rng: random.Random, scene: frozenset[str], last: bool) -> Goal | None:
    """One goal of a compound instruction; looking at an object keeps it in the hand, so only last."""
    task = rng.choice(SINGLE_TYPES if last else SINGLE_TYPES[:1] + SINGLE_TYPES[2:])
    r = rng.random()
    return sample_goal(scenes, rng, task, scene, sliced=r < 0.12 and task is not T.LOOK_AT_OBJ_IN_LIGHT,
                       hidden=0.12 <= r < 0.2 and task is not T.LOOK_AT_OBJ_IN_LIGHT)


JOINERS = (", then ", ", and then ", ". Then ", ". After that, ", ", and ", "; then ", ". Next, ", ", after that ")


def join(clauses: list[str], rng: random.Random) -> str:
    text = clauses[0]
    for i, c in enumerate(clauses[1:], 1):
        j = P.pick(rng, JOINERS)
        if i == len(clauses) - 1 and len(clauses) > 2 and rng.random() < 0.5:
            j = P.pick(rng, (", and finally ", ". Finally, ", ", and lastly "))
        text += j + c
    return sentence(text)


def compound(scenes: Scenes, rng: random.Random, alfred: list[tuple[str, Goal]] | None = None) -> tuple[str, list[Goal]]:
    """2-3 goals in one instruction; with `alfred`, some parts are real ALFRED goal sentences."""
    def make():
        n = rng.choice((2, 2, 2, 3))
        scene = scenes.draw(rng)
        goals, parts = [], []
        for i in range(n):
            if alfred and rng.random() < 0.35:
                text, g = rng.choice(alfred)
                if g.task_type is T.LOOK_AT_OBJ_IN_LIGHT and i < n - 1:
                    return None
                part = text.strip().rstrip(".!").strip()
                part = part[:1].lower() + part[1:]
            else:
                g = _any_goal(scenes, rng, scene, last=i == n - 1)
                if g is None:
                    return None
                part = P.clause(g, rng)
            goals.append(g)
            parts.append(part)
        return join(parts, rng), goals
    return _retry(make)


def long(scenes: Scenes, rng: random.Random) -> tuple[str, list[Goal]]:
    """3-5 goals whose plan has at least 25 steps."""
    def make():
        scene = scenes.draw(rng)
        goals = []
        n = rng.choice((3, 4, 4, 5))
        for i in range(n):
            g = _any_goal(scenes, rng, scene, last=i == n - 1)
            if g is None:
                return None
            if rng.random() < 0.2 and g.task_type in (T.PICK_AND_PLACE_SIMPLE,):
                g = replace(g, task_type=T.PICK_TWO_OBJ_AND_PLACE)
            goals.append(g)
        if len(expand_all(goals)) < 25:
            return None
        if rng.random() < 0.4 and all(g.task_type in (T.PICK_AND_PLACE_SIMPLE, T.PICK_TWO_OBJ_AND_PLACE)
                                      and not g.sliced and not g.container for g in goals):
            items = []
            for g in goals:
                what = P.count_phrase(g.repeats, g.object, rng) if g.repeats > 1 else f"the {say(g.object, rng)}"
                verb = "go" if g.repeats > 1 else "goes"
                items.append(f"{what} {verb} {P.prep(g.parent, rng)} the {say(g.parent, rng)}")
            head = P.pick(rng, ("Tidy up", "Put things away", "Clean up the room", "Unpack the groceries",
                                "Clear off the counter", "Organize the room"))
            return f"{head}: {', '.join(items[:-1])}, and {items[-1]}.", goals
        return join([P.clause(g, rng) for g in goals], rng), goals
    return _retry(make)


def ontology(scenes: Scenes, rng: random.Random) -> tuple[str, list[Goal]]:
    """One goal of an ALFRED type over any ontology type, ALFRED's own or not."""
    def make():
        task = rng.choice(SINGLE_TYPES)
        sliced = rng.random() < 0.15 and task is not T.LOOK_AT_OBJ_IN_LIGHT
        g = sample_goal(scenes, rng, task, None, sliced=sliced, any_object=True)
        return (sentence(P.clause(g, rng)), [g]) if g else None
    return _retry(make)


GENERATORS = {"quantity": quantity, "hidden": hidden, "prefix": prefix, "compound": compound, "long": long,
              "ontology": ontology}
