"""Re-Plan strategies behind one interface: `embedding` (default) and `llm` (for comparison)."""

from robogpt_replan.backends.base import Decision, Query, ReplanBackend
from robogpt_replan.backends.embedding import EmbeddingMatcher
from robogpt_replan.backends.llm import LLMStrategy

__all__ = ["Decision", "EmbeddingMatcher", "LLMStrategy", "Query", "ReplanBackend"]
