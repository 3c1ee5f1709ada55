"""Which backends exist and how each is built from the settings (config names the implementation)."""

from __future__ import annotations

import importlib.util
import logging
from collections.abc import Callable

from robogpt_planner.backends.base import PlannerBackend
from robogpt_planner.match import Matcher
from robogpt_planner.settings import PlannerSettings


def _template(settings: PlannerSettings) -> PlannerBackend:
    from robogpt_planner.backends.template import TemplateBackend

    return TemplateBackend(settings.template_goal_model, settings.template_steps_model)


def _robo(settings: PlannerSettings) -> PlannerBackend:
    from robogpt_planner.backends import robo  # the robo engineer's module: create(settings)

    return robo.create(settings)


def matcher(settings: PlannerSettings) -> tuple[Matcher, Callable[[], None] | None]:
    """The Match stage the LLM backends share, and the call that loads its embeddings (if enabled
    and sentence-transformers is installed)."""
    if settings.match_embeddings and importlib.util.find_spec("sentence_transformers"):
        from robogpt_planner.embed import TypeEmbedder

        embedder = TypeEmbedder()
        return Matcher(embedder, settings.match_min_similarity), embedder.load
    return Matcher(None, settings.match_min_similarity), None


def _hf(settings: PlannerSettings) -> PlannerBackend:
    from robogpt_planner.backends.hf import HFBackend

    return HFBackend(settings, *matcher(settings))


def _openai(settings: PlannerSettings) -> PlannerBackend:
    from robogpt_planner.backends.openai import OpenAIBackend

    return OpenAIBackend(settings, *matcher(settings))


log = logging.getLogger("robogpt.planner")

FACTORIES: dict[str, Callable[[PlannerSettings], PlannerBackend]] = {
    "robo": _robo,
    "template": _template,
    "hf": _hf,
    "openai": _openai,
}


def available(name: str) -> bool:
    """Whether the backend's module is installed (robo / hf / openai ship separately)."""
    return importlib.util.find_spec(f"robogpt_planner.backends.{name}") is not None


def build_backends(settings: PlannerSettings) -> dict[str, PlannerBackend]:
    unknown = [n for n in settings.backends if n not in FACTORIES]
    if unknown:
        raise ValueError(f"PLANNER_BACKENDS names unknown backends {unknown}; known: {sorted(FACTORIES)}")
    backends: dict[str, PlannerBackend] = {}
    for name in settings.backends:
        if not available(name):
            continue
        try:
            backends[name] = FACTORIES[name](settings)
        except ImportError as exc:  # a backend whose libraries are missing is left out, not fatal
            log.warning("backend left out", extra={"fields": {"backend": name, "reason": str(exc)}})
    return backends
