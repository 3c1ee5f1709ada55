"""Re-Plan strategies behind one interface: `embedding` (default) and `llm` (for comparison).

`STRATEGIES` (the kit's registry) lists them (`GET /backends`); `settings.strategy` picks the one a
request without `strategy` gets. Every factory is called as `factory(settings, matcher=...)`: the
`llm` strategy ranks the candidates with the embedding matcher it is given.
"""

from robogpt_shared.kit.registry import Registry

from robogpt_replan.backends.base import Decision, Query, ReplanBackend
from robogpt_replan.backends.embedding import EmbeddingMatcher
from robogpt_replan.backends.llm import LLMStrategy

STRATEGIES: Registry[ReplanBackend] = Registry("replan")
STRATEGIES.register("embedding", "robogpt_replan.backends.embedding:create",
                    summary="the most similar candidate by sentence embedding (all-MiniLM-L6-v2), above a threshold")
STRATEGIES.register("llm", "robogpt_replan.backends.llm:create",
                    summary="an OpenAI-compatible chat model picks the substitute (needs REPLAN_LLM_BASE_URL)")

__all__ = ["STRATEGIES", "Decision", "EmbeddingMatcher", "LLMStrategy", "Query", "ReplanBackend"]
