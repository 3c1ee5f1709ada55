"""Natural-language renderings of one goal: the clauses the instruction templates are built from.

`clause(goal, rng)` gives an imperative clause ("heat the apple and put it on the table"), with
no capital and no full stop, that names exactly what the goal asks: the object, its receptacle,
the treatment, a slice, a count, a movable receptacle, a lamp, a closed container. `say` draws one
of a type's surface forms (robogpt_planner.type_names), `plural` and `article` go with it.
"""

from __future__ import annotations

import random

from robogpt_shared.plan import Goal, TaskType

from robogpt_planner.type_names import names

_IRREGULAR = {
    "knife": "knives", "butter knife": "butter knives", "table knife": "table knives",
    "shelf": "shelves", "set of keys": "sets of keys", "keys": "sets of keys", "head of lettuce": "heads of lettuce",
    "glass": "glasses", "dish": "dishes", "box": "boxes", "watch": "watches", "wristwatch": "wristwatches",
    "bar of soap": "bars of soap", "bottle of wine": "bottles of wine", "roll of toilet paper": "rolls of toilet paper",
    "cup of coffee": "cups of coffee", "tomato": "tomatoes", "potato": "potatoes", "slice of apple": "slices of apple",
    "slice of bread": "slices of bread", "piece of bread": "pieces of bread", "toast": "slices of toast",
    "bottle of soap": "bottles of soap", "box of tissues": "boxes of tissues", "tissues": "boxes of tissues",
    "salt": "salt shakers", "pepper": "pepper shakers", "paper": "newspapers", "spray": "spray bottles",
    "soap": "bars of soap", "lettuce": "heads of lettuce", "wine": "bottles of wine", "bread": "loaves of bread",
}


def say(type_name: str, rng: random.Random, plain_share: float = 0.4) -> str:
    """One surface form: the plain name with probability `plain_share`, else a synonym."""
    options = names(type_name)
    if len(options) == 1 or rng.random() < plain_share:
        return options[0]
    return rng.choice(options[1:])


def plural(noun: str) -> str:
    if noun in _IRREGULAR:
        return _IRREGULAR[noun]
    if noun.endswith(("s", "x", "ch", "sh")):
        return noun + "es"
    if noun.endswith("y") and noun[-2:-1] not in "aeiou":
        return noun[:-1] + "ies"
    return noun + "s"


def article(noun: str, rng: random.Random) -> str:
    """"the", "a" or "an" before a noun."""
    if rng.random() < 0.5:
        return "the"
    return "an" if noun[:1] in "aeiou" else "a"


NUMBERS = {2: "two", 3: "three", 4: "four", 5: "five"}
CONTAINER_LIKE = frozenset({
    "Drawer", "Fridge", "Cabinet", "Box", "GarbageCan", "SinkBasin", "Bowl", "Cup", "Mug", "Pot", "Pan",
    "Microwave", "Safe", "LaundryHamper", "BathtubBasin", "Toaster", "CoffeeMachine",
})
PUT = ("put", "place", "set", "leave", "move", "bring", "drop", "put", "place")
TAKE = ("pick up", "take", "grab", "get", "fetch")
WASH = ("wash", "rinse", "clean", "rinse off", "wash off")
CLEAN_ADJ = ("clean", "washed", "rinsed")
HEAT = ("heat", "warm up", "microwave", "heat up", "cook", "warm")
HOT_ADJ = ("hot", "warm", "heated", "microwaved", "cooked")
CHILL = ("chill", "cool", "cool down", "refrigerate", "cool off")
COLD_ADJ = ("cold", "chilled", "cool", "refrigerated")
EXAMINE = ("examine", "look at", "inspect", "study", "check out", "read")


def pick(rng: random.Random, options) -> str:
    return rng.choice(options)


def act(verb: str, obj: str) -> str:
    """Verb + object; a pronoun goes inside a phrasal verb ("warm it up", "warm up the apple")."""
    if obj in ("it", "them") and " " in verb and verb.split()[-1] in ("up", "down", "off"):
        v, particle = verb.rsplit(" ", 1)
        return f"{v} {obj} {particle}"
    return f"{verb} {obj}"


def prep(receptacle: str, rng: random.Random) -> str:
    if receptacle in CONTAINER_LIKE:
        return pick(rng, ("in", "into", "inside", "in"))
    return pick(rng, ("on", "onto", "on top of", "on"))


def recep(name: str, rng: random.Random) -> str:
    return f"{pick(rng, ('the', 'the', 'a'))} {say(name, rng)}"


def thing(name: str, rng: random.Random) -> str:
    noun = say(name, rng)
    return f"{article(noun, rng)} {noun}"


def count_phrase(n: int, name: str, rng: random.Random) -> str:
    word = NUMBERS[n] if rng.random() < 0.85 else str(n)
    if n == 2 and rng.random() < 0.15:
        word = "both" if rng.random() < 0.5 else "a pair of"
    return f"{word} {plural(say(name, rng))}"


def slice_of(o: str, rng: random.Random) -> str:
    noun = say(o, rng, plain_share=0.7)
    return pick(rng, (f"a slice of {noun}", f"a sliced {noun}", f"a piece of sliced {noun}", f"a {noun} slice",
                      f"a slice of {noun}"))


def place_part(goal: Goal, pron: str, rng: random.Random) -> str:
    """The end of a clause: where the object goes ("put it on the table")."""
    t = goal.task_type
    if t is TaskType.LOOK_AT_OBJ_IN_LIGHT:
        lamp = say(goal.toggle, rng)
        return pick(rng, (f"turn on the {lamp}", f"switch on the {lamp}", f"look at {pron} under the {lamp}",
                          f"examine {pron} by the light of the {lamp}", f"hold {pron} while turning on the {lamp}"))
    if t is TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP:
        m = say(goal.mrecep, rng)
        return pick(rng, (
            f"put {pron} in a {m} and {pick(rng, PUT)} the {m} {prep(goal.parent, rng)} {recep(goal.parent, rng)}",
            f"{pick(rng, PUT)} {pron} into the {m}, then move the {m} to {recep(goal.parent, rng)}",
            f"drop {pron} into a {m} and carry the {m} to {recep(goal.parent, rng)}",
        ))
    return f"{pick(rng, PUT)} {pron} {prep(goal.parent, rng)} {recep(goal.parent, rng)}"


def treatment(goal: Goal, pron: str, rng: random.Random) -> str | None:
    """The treatment verb phrase ("heat it in the microwave"), None for plain placing / looking."""
    t = goal.task_type
    if t is TaskType.PICK_HEAT_THEN_PLACE:
        if goal.heat_source == "StoveBurner":
            v = say(goal.vessel, rng)
            return pick(rng, (f"cook {pron} in the {v} on the stove", f"fry {pron} in a {v}",
                              f"heat {pron} in the {v} on the {say('StoveBurner', rng)}", f"warm {pron} up on the stove"))
        return pick(rng, (act(pick(rng, HEAT), pron), act(pick(rng, HEAT), pron) + " in the microwave",
                          act(pick(rng, HEAT), pron)))
    if t is TaskType.PICK_COOL_THEN_PLACE:
        return pick(rng, (act(pick(rng, CHILL), pron), act(pick(rng, CHILL), pron) + f" in the {say('Fridge', rng)}"))
    if t is TaskType.PICK_CLEAN_THEN_PLACE:
        where = f" in the {say(goal.basin, rng)}" if goal.basin == "BathtubBasin" or rng.random() < 0.3 else ""
        return act(pick(rng, WASH), pron) + where
    return None


def obtain_part(goal: Goal, rng: random.Random) -> str:
    """How the object is first got: taken, cut, or taken out of a closed container."""
    if goal.sliced:
        o = say(goal.object, rng, plain_share=0.7)
        return pick(rng, (f"slice {article(o, rng)} {o} and take a piece", f"cut the {o} and pick up a slice",
                          f"cut a slice of {o} with a knife and take it", f"slice the {o} and grab one slice"))
    noun_phrase = thing(goal.object, rng)
    if goal.container:
        c = say(goal.container, rng)
        return pick(rng, (f"take {noun_phrase} out of the {c}", f"get {noun_phrase} from the {c}",
                          f"fish {noun_phrase} out of the {c}", f"open the {c}, take out {noun_phrase}"))
    return f"{pick(rng, TAKE)} {noun_phrase}"


def fused(goal: Goal, rng: random.Random) -> str | None:
    """A one-verb form ("put a hot apple on the table"), when the goal allows one."""
    t, n = goal.task_type, goal.repeats
    if goal.container or (goal.heat_source == "StoveBurner") or goal.basin == "BathtubBasin":
        return None
    if goal.sliced:
        obj = slice_of(goal.object, rng)
    elif n > 1:
        obj = count_phrase(n, goal.object, rng)
    else:
        obj = thing(goal.object, rng)
    if t in (TaskType.PICK_AND_PLACE_SIMPLE, TaskType.PICK_TWO_OBJ_AND_PLACE):
        return f"{pick(rng, PUT)} {obj} {prep(goal.parent, rng)} {recep(goal.parent, rng)}"
    if t is TaskType.LOOK_AT_OBJ_IN_LIGHT and n == 1:
        return f"{pick(rng, EXAMINE)} {obj} {pick(rng, ('under', 'by', 'in the light of', 'using'))} the {say(goal.toggle, rng)}"
    adj = {TaskType.PICK_HEAT_THEN_PLACE: HOT_ADJ, TaskType.PICK_COOL_THEN_PLACE: COLD_ADJ,
           TaskType.PICK_CLEAN_THEN_PLACE: CLEAN_ADJ}.get(t)
    if adj is not None and n == 1:
        noun = obj.split(" ", 1)[1] if obj.startswith(("a ", "an ", "the ")) else obj
        return f"{pick(rng, PUT)} a {pick(rng, adj)} {noun} {prep(goal.parent, rng)} {recep(goal.parent, rng)}"
    if t is TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP and n == 1 and not goal.sliced:
        m = say(goal.mrecep, rng)
        return f"{pick(rng, PUT)} a {m} with {obj} in it {prep(goal.parent, rng)} {recep(goal.parent, rng)}"
    return None


def clause(goal: Goal, rng: random.Random) -> str:
    """An imperative clause that says exactly what the goal asks."""
    if rng.random() < 0.45:
        one = fused(goal, rng)
        if one is not None:
            return one
    n = goal.repeats
    if n > 1:  # repeated goals name the count up front
        what = count_phrase(n, goal.object, rng) if not goal.sliced else f"{NUMBERS.get(n, n)} slices of {say(goal.object, rng, 0.8)}"
        treat = treatment(goal, "them", rng)
        end = place_part(goal, "them", rng)
        if treat:
            return f"{treat.replace(' them', ' ' + what, 1)}, one at a time, and {end}"
        return end.replace(" them", " " + what, 1)
    first = obtain_part(goal, rng)
    treat = treatment(goal, "it", rng)
    end = place_part(goal, "it", rng)
    if treat:
        return f"{first}, {treat}, and {end}" if rng.random() < 0.5 else f"{first}, {treat} and then {end}"
    return f"{first} and {end}" if rng.random() < 0.6 else f"{first}, then {end}"
