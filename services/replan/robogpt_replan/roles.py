"""Affordance before similarity: what a substitute must be able to do in the plan, and the check.

The role comes from the request's `needs` and, when the target is an ontology type and a `plan` is
given, from the steps on the target (or on its sliced form):

| step on the target | the substitute must |
| --- | --- |
| `Pickup T` | be pickupable |
| `Open T` / `Close T` | be openable |
| `ToggleOn T` / `ToggleOff T` | be toggleable |
| `Slice T` | be sliceable |
| `Put T` while holding X | be a receptacle that accepts X |
| `Put R` while holding T | be accepted by R; heatable if R is a Microwave, coolable if a Fridge, cleanable if a SinkBasin |
| `Slice Y` while holding T | cut (a Knife or a ButterKnife: ALFRED slices with nothing else) |

When the target is an ontology type, a substitute must also offer every interaction the ontology
gives the target type itself (`OWN`: pickupable, receptacle, openable, toggleable), whether or not this
plan uses it yet: the stand-in takes the target's place in the rest of the task, and a thing that
cannot do what the named thing does is another kind of thing. A Pot holds food and a Kettle holds
nothing, so a Kettle is no Pot, whatever family they share; a Chair offers no interaction an ArmChair
lacks, so an ArmChair stands in for it. And it must be a thing of the target type's kind (the
lexicon's `kind`: what stands in for the use), share one of its names, or be a kind of it (its is_a
names the target: a BathtubBasin is a bathtub). Two ontology types whose names merely sound alike
are not substitutes: a Cup is no Pot (their names' cosine is 0.81), a Fork no Spoon (one spears,
the other scoops), a PaperTowel no HandTowel.

Every check but the kind is read from the ontology (ALFRED's object flags and receptacle rules), the
kind from Re-Plan's lexicon (data/types.yaml), so a pot is never a fridge and a spoon never cuts,
however close their embeddings are.
"""

from __future__ import annotations

from collections.abc import Sequence

from robogpt_shared.contracts.plan import Action, PlanStep
from robogpt_shared.contracts.replan import Needs
from robogpt_shared.ontology import canonical_type, load_ontology
from robogpt_replan.lexicon import load_lexicon

CUTTERS = frozenset({"Knife", "ButterKnife"})
TREATS = {"Microwave": "heatable", "Fridge": "coolable", "SinkBasin": "cleanable"}
OWN = ("pickupable", "receptacle", "openable", "toggleable")  # what one can do with a thing in ALFRED
FLAG = {Action.PICKUP: "pickupable", Action.OPEN: "openable", Action.CLOSE: "openable",
        Action.TOGGLE_ON: "toggleable", Action.TOGGLE_OFF: "toggleable", Action.SLICE: "sliceable"}


def needs_from_plan(plan: Sequence[PlanStep], target: str) -> Needs:
    """The role `target` plays in `plan` (see the table above)."""
    mine = {target, f"{target}Sliced"}
    affordances: set[str] = set()
    holds: set[str] = set()
    fits_in: set[str] = set()
    held: str | None = None
    for step in plan:
        obj = step.object
        if obj in mine and step.action in FLAG and not (step.action is Action.SLICE and obj != target):
            affordances.add(FLAG[step.action])
        if step.action is Action.PUT and not (obj in mine and held in mine):  # "Put T" holding T: no role
            if obj in mine and held is not None:
                holds.add(held)
            if held in mine:
                fits_in.add(obj)
                if obj in TREATS:
                    affordances.add(TREATS[obj])
        if step.action is Action.PUT:
            held = None
        elif step.action is Action.SLICE and held in mine:
            affordances.add("cuts")
        if step.action is Action.PICKUP:
            held = obj
    return Needs(affordances=sorted(affordances), holds=sorted(holds), fits_in=sorted(fits_in))


def merge(*needs: Needs | None) -> Needs:
    given = [n for n in needs if n is not None]
    return Needs(affordances=sorted({a for n in given for a in n.affordances}),
                 holds=sorted({canonical_type(h) or h for n in given for h in n.holds}),
                 fits_in=sorted({canonical_type(f) or f for n in given for f in n.fits_in}))


def kindred(candidate: str, target_type: str) -> bool:
    """Whether `candidate` can stand in for the ontology type `target_type` at all: the same kind, a
    name in common, or a kind of it."""
    lexicon = load_lexicon()
    mine, theirs = lexicon[target_type], lexicon[candidate]
    return mine.kind == theirs.kind or not set(mine.names).isdisjoint((*theirs.names, *theirs.is_a))


def failures(candidate: str, needs: Needs, target_type: str | None = None) -> list[str]:
    """The role checks `candidate` fails ([] when it can play the role); with `target_type`, also
    whether it is another kind of thing ("another kind than Pot: cookware") and each interaction of
    the target type's own that it lacks ("receptacle, as Pot is")."""
    onto = load_ontology()
    info = onto.objects[candidate]
    out = []
    if target_type is not None and target_type != candidate:
        if not kindred(candidate, target_type):
            out.append(f"another kind than {target_type}: {load_lexicon()[target_type].kind}")
        own = onto.objects[target_type]
        out += [f"{flag}, as {target_type} is" for flag in OWN if getattr(own, flag) and not getattr(info, flag)]
    for a in needs.affordances:
        ok = candidate in CUTTERS if a == "cuts" else bool(getattr(info, a))
        if not ok:
            out.append(a)
    out += [f"holds {x}" for x in needs.holds if not (info.receptacle and onto.accepts(candidate, x))]
    out += [f"fits in {r}" for r in needs.fits_in if not onto.accepts(r, candidate)]
    return out
