"""Wire models and errors of the Re-Plan service: `POST /replan`, `POST /replan/batch`.

Re-Plan is called when a subgoal names an object the robot could not find after exploring. It
compares the target with the confirmed inventory of the semantic map and names the most similar
confirmed object, or abstains (`replacement: null`) when nothing there is the same kind of thing.

`target` is an ontology type name ("CoffeeTable") or a free-text noun ("couch", "trash can").
Candidates must be ontology types (case/space-insensitive, normalised like `PlanStep.object`): the
semantic map only holds such types, and a replacement must be valid in a canonical plan. A candidate
the ontology does not know is rejected with 422 `unknown_candidate_type`.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Literal

from pydantic import ConfigDict, Field, field_validator

from robogpt_shared.contracts.base import Contract
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.kit.errors import InvalidInput, Unavailable, UpstreamError

MAX_TARGET_CHARS = 200
MAX_CANDIDATES = 500
MAX_PLAN_STEPS = 256
MAX_BATCH = 256


class ReplanStrategy(StrEnum):
    """`embedding`: sentence-embedding similarity (default, no LLM call); `llm`: ask an
    OpenAI-compatible chat model (off unless the service is configured with an endpoint)."""

    EMBEDDING = "embedding"
    LLM = "llm"


Affordance = Literal["pickupable", "openable", "toggleable", "sliceable", "heatable", "coolable", "cleanable", "cuts"]


class Needs(Contract):
    """The role a substitute must play in the plan, checked against the ontology before any
    similarity: its `affordances` (`cuts`: a knife, the only thing ALFRED slices with), the object
    types it must accept as a receptacle (`holds`), the receptacles that must accept it
    (`fits_in`). With a `plan` and a target that is a type, Re-Plan derives them from the steps on
    the target (robogpt_replan.roles) and adds these."""

    affordances: list[Affordance] = Field(default_factory=list, max_length=8)
    holds: list[str] = Field(default_factory=list, max_length=16)
    fits_in: list[str] = Field(default_factory=list, max_length=16)


class Candidate(Contract):
    """One confirmed object of the semantic map; `pixels` (how much of it was seen) breaks ties."""

    object_type: str = Field(..., min_length=1, max_length=MAX_TARGET_CHARS)
    pixels: int | None = Field(None, ge=0)


class ReplanRequest(Contract):
    model_config = ConfigDict(json_schema_extra={"examples": [
        {"target": "Mug",
         "candidates": [{"object_type": "Cup", "pixels": 1450}, {"object_type": "Bowl", "pixels": 900},
                        {"object_type": "Apple", "pixels": 310}],
         "plan": [{"action": "Navigate", "object": "Mug"}, {"action": "Pickup", "object": "Mug"},
                  {"action": "Navigate", "object": "SinkBasin"},
                  {"action": "Put", "object": "SinkBasin"}]}]})

    target: str = Field(..., min_length=1, max_length=MAX_TARGET_CHARS)
    candidates: list[Candidate] = Field(..., max_length=MAX_CANDIDATES)
    plan: list[PlanStep] | None = Field(
        None, max_length=MAX_PLAN_STEPS, description="returned with the target replaced in every step"
    )
    threshold: float | None = Field(
        None, ge=0.0, le=1.0, description="substitute only at or above this similarity (default: the service's)"
    )
    strategy: ReplanStrategy | None = Field(None, description="default: the service's strategy setting")
    needs: Needs | None = Field(None, description="the role the substitute must play (added to what `plan` implies)")

    @field_validator("target")
    @classmethod
    def _target(cls, value: str) -> str:
        if not value.strip():
            raise ValueError("target must not be empty or whitespace")
        return value.strip()


class RankedCandidate(Contract):
    """`fails`: the role checks this candidate failed (e.g. `holds Apple`, `openable`); a candidate
    that fails any is never the replacement, whatever its similarity."""

    object_type: str
    similarity: float
    fails: list[str] = Field(default_factory=list)


class ReplanResponse(Contract):
    """`replacement` is the most similar candidate that can play the target's role (`needs`), when
    its similarity reaches `threshold`, else null.

    `similarity` is that candidate's score even when abstaining (0.0 when none can play the role);
    `ranked` lists every distinct candidate type, best first, each with the role checks it failed;
    `needs` is the role that was checked. With the `llm` strategy the
    replacement is the model's choice and `ranked` still holds the embedding scores.
    `replaced_steps` are the indices of `plan` whose object was rewritten.
    """

    target: str
    target_type: str | None = Field(description="the ontology type the target names, if any")
    replacement: str | None
    similarity: float
    threshold: float
    ranked: list[RankedCandidate]
    plan: list[PlanStep] | None = None
    replaced_steps: list[int] = Field(default_factory=list)
    strategy: ReplanStrategy
    needs: Needs = Field(default_factory=lambda: Needs())
    latency_ms: float


class ReplanBatchRequest(Contract):
    model_config = ConfigDict(json_schema_extra={"examples": [
        {"items": [{"target": "couch", "candidates": [{"object_type": "Sofa"}, {"object_type": "Bed"}]},
                   {"target": "Knife", "candidates": [{"object_type": "ButterKnife"}, {"object_type": "Spatula"}],
                    "needs": {"affordances": ["cuts"]}}]}]})

    items: list[ReplanRequest] = Field(..., min_length=1, max_length=MAX_BATCH)


class ReplanItemError(Contract):
    """Why one batch item has no result (the same code and message `/replan` would answer with)."""

    code: str
    message: str
    status: int


class ReplanBatchItem(Contract):
    """Exactly one of `result` / `error` is set."""

    result: ReplanResponse | None = None
    error: ReplanItemError | None = None


class ReplanBatchResponse(Contract):
    results: list[ReplanBatchItem]
    latency_ms: float


class UnknownCandidateType(InvalidInput):
    """A candidate names no ontology type (the semantic map holds only ontology types)."""

    code = "unknown_candidate_type"


class UnknownNeedType(InvalidInput):
    """`needs.holds` or `needs.fits_in` names no ontology type."""

    code = "unknown_need_type"


class ModelNotReady(Unavailable):
    """The embedding model or the ontology embeddings are not loaded yet (or failed to load)."""

    code = "model_not_ready"


class LLMNotConfigured(InvalidInput):
    """The `llm` strategy was asked for but this deployment has no endpoint (REPLAN_LLM_BASE_URL):
    a request this server cannot serve as asked, like the planner's `unknown_backend`."""

    code = "llm_not_configured"


class LLMUnavailable(Unavailable):
    """The LLM endpoint could not be reached or timed out."""

    code = "llm_unavailable"


class LLMBadResponse(UpstreamError):
    """The LLM endpoint answered an error status, or an answer that names no listed candidate."""

    code = "llm_bad_response"
