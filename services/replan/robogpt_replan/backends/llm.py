"""The comparison strategy: ask an OpenAI-compatible chat model to pick the substitute.

Off by default. It speaks the chat-completions protocol (`POST {base_url}/chat/completions`) that
the planner's `openai` backend speaks, directly with httpx. The threshold does not apply: the model
picks a listed candidate or null; `ranked` still carries the embedding scores for comparison.
"""

from __future__ import annotations

import json
import re
from typing import Any

import httpx

from robogpt_shared.contracts.replan import LLMBadResponse, LLMNotConfigured, LLMUnavailable, ReplanStrategy
from robogpt_shared.ontology import canonical_type
from robogpt_replan.backends.base import Decision, Query
from robogpt_replan.backends.embedding import EmbeddingMatcher
from robogpt_replan.settings import ReplanSettings

SYSTEM_PROMPT = (
    "You are the Re-Plan module of a household robot. A step of its plan names an object that the robot "
    "could not find. Choose the one listed object that is the same kind of thing and can stand in for it, "
    "or none if nothing listed is the same kind of thing: a wrong substitute is worse than none. "
    'Answer with JSON only: {"replacement": "<a listed name>"} or {"replacement": null}.'
)
_JSON_OBJECT = re.compile(r"\{.*\}", re.DOTALL)


def user_prompt(query: Query) -> str:
    return f"Object not found: {query.target}\nObjects present: {', '.join(query.candidates)}"


def parse_choice(content: str, candidates: tuple[str, ...]) -> str | None:
    """The candidate the model named, or None; LLMBadResponse for anything else."""
    match = _JSON_OBJECT.search(content)
    try:
        answer = json.loads(match.group(0)) if match else None
    except json.JSONDecodeError:
        answer = None
    if not isinstance(answer, dict) or "replacement" not in answer:
        raise LLMBadResponse("the LLM did not answer with {\"replacement\": ...}", detail={"content": content[:500]})
    choice = answer["replacement"]
    if choice is None or (isinstance(choice, str) and choice.strip().lower() in ("", "none", "null")):
        return None
    name = canonical_type(choice) if isinstance(choice, str) else None
    if name not in candidates:
        raise LLMBadResponse(
            "the LLM named an object that is not a candidate", detail={"replacement": choice, "candidates": candidates}
        )
    return name


class LLMStrategy:
    name = ReplanStrategy.LLM

    def __init__(
        self,
        matcher: EmbeddingMatcher,
        *,
        base_url: str,
        model: str,
        api_key: str | None = None,
        timeout_s: float = 20.0,
        transport: httpx.AsyncBaseTransport | None = None,
    ) -> None:
        self.matcher = matcher
        self.model = model
        headers = {"Authorization": f"Bearer {api_key}"} if api_key else {}
        self._http = httpx.AsyncClient(
            base_url=base_url.rstrip("/"), timeout=timeout_s, headers=headers, transport=transport
        )

    async def aclose(self) -> None:
        await self._http.aclose()

    async def chat(self, messages: list[dict[str, str]]) -> str:
        body: dict[str, Any] = {"model": self.model, "messages": messages, "temperature": 0.0, "max_tokens": 64}
        try:
            response = await self._http.post("/chat/completions", json=body)
        except httpx.TimeoutException as exc:
            raise LLMUnavailable("the LLM endpoint timed out", detail=str(exc)) from exc
        except httpx.TransportError as exc:
            raise LLMUnavailable(f"the LLM endpoint is unreachable at {self._http.base_url}", detail=str(exc)) from exc
        if not response.is_success:
            raise LLMBadResponse(f"the LLM endpoint answered {response.status_code}", detail=response.text[:500])
        try:
            content = response.json()["choices"][0]["message"]["content"]
        except (ValueError, KeyError, IndexError, TypeError) as exc:
            raise LLMBadResponse("the LLM endpoint answered outside the chat-completions protocol",
                                 detail=response.text[:500]) from exc
        if not isinstance(content, str):
            raise LLMBadResponse("the LLM answer has no text content", detail=response.text[:500])
        return content

    async def decide(self, query: Query) -> Decision:
        ranked = await self.matcher.ranked(query)
        if not ranked:
            return Decision(replacement=None, similarity=0.0, ranked=[])
        content = await self.chat(
            [{"role": "system", "content": SYSTEM_PROMPT}, {"role": "user", "content": user_prompt(query)}]
        )
        choice = parse_choice(content, query.candidates)
        scores = dict(ranked)
        return Decision(replacement=choice, similarity=scores[choice] if choice else ranked[0][1], ranked=ranked)


def create(settings: ReplanSettings, *, matcher: EmbeddingMatcher) -> LLMStrategy:
    """The registry's factory (backends.STRATEGIES): the settings' endpoint, ranking with `matcher`."""
    if not settings.llm_base_url:
        raise LLMNotConfigured("the llm strategy needs REPLAN_LLM_BASE_URL (and REPLAN_LLM_MODEL)")
    return LLMStrategy(matcher, base_url=settings.llm_base_url, model=settings.llm_model,
                       api_key=settings.llm_api_key, timeout_s=settings.llm_timeout_s)
