"""The canonical plan step (spec/plan.md): `{"action": A, "object": T}`, text form `Navigate Fridge`.

`object` is an ALFRED object type exactly as named in the ontology; a name that differs only in
case, spaces or punctuation ("sink basin") is normalised to the ontology's spelling ("SinkBasin"),
and a name the ontology does not know is rejected, so a `PlanStep` is always a valid step.
"""

from __future__ import annotations

from collections.abc import Iterable
from enum import StrEnum

from pydantic import ConfigDict, field_validator

from robogpt_shared.contracts.base import Contract
from robogpt_shared.ontology import canonical_type


class Action(StrEnum):
    """The eight canonical actions of spec/plan.md."""

    NAVIGATE = "Navigate"
    PICKUP = "Pickup"
    PUT = "Put"
    OPEN = "Open"
    CLOSE = "Close"
    TOGGLE_ON = "ToggleOn"
    TOGGLE_OFF = "ToggleOff"
    SLICE = "Slice"


_ACTION_BY_LOWER = {a.value.lower(): a for a in Action}


class PlanStep(Contract):
    """One robot-friendly binary B_n: an action on an ALFRED object type."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    action: Action
    object: str

    @field_validator("object")
    @classmethod
    def _known_type(cls, value: str) -> str:
        name = canonical_type(value)
        if name is None:
            raise ValueError(f"unknown object type {value!r} (not in the ALFRED ontology)")
        return name

    @property
    def text(self) -> str:
        return f"{self.action.value} {self.object}"

    def __str__(self) -> str:
        return self.text

    @classmethod
    def parse(cls, text: str) -> PlanStep:
        """`"Navigate Fridge"` → `PlanStep(action=Navigate, object="Fridge")`; ValueError if malformed."""
        parts = text.strip().split(maxsplit=1)
        if len(parts) != 2:
            raise ValueError(f"a plan step is '<Action> <ObjectType>', got {text!r}")
        action = _ACTION_BY_LOWER.get(parts[0].lower())
        if action is None:
            raise ValueError(f"unknown action {parts[0]!r} in {text!r}")
        return cls(action=action, object=parts[1])


def step(action: Action | str, obj: str) -> PlanStep:
    """Shorthand used by the expansion code: `step("Navigate", "Fridge")`."""
    return PlanStep(action=Action(action), object=obj)


def plan_text(plan: Iterable[PlanStep]) -> str:
    """The text form, one step per line."""
    return "\n".join(s.text for s in plan)


def parse_plan_text(text: str) -> list[PlanStep]:
    """Inverse of `plan_text`; also accepts comma-separated steps on one line."""
    items = [p for line in text.splitlines() for p in line.split(",")]
    return [PlanStep.parse(p) for p in items if p.strip()]
