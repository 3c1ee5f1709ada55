"""Which backends exist and how each is built from the settings (config names the implementation)."""

from __future__ import annotations

import importlib.util
from collections.abc import Callable

from robogpt_planner.backends.base import PlannerBackend
from robogpt_planner.settings import PlannerSettings


def _template(settings: PlannerSettings) -> PlannerBackend:
    from robogpt_planner.backends.template import TemplateBackend

    return TemplateBackend(settings.template_goal_model, settings.template_steps_model)


def _robo(settings: PlannerSettings) -> PlannerBackend:
    from robogpt_planner.backends import robo  # the robo engineer's module: create(settings)

    return robo.create(settings)


def _hf(settings: PlannerSettings) -> PlannerBackend:
    from robogpt_planner.backends.hf import HFBackend

    return HFBackend(settings)


def _openai(settings: PlannerSettings) -> PlannerBackend:
    from robogpt_planner.backends.openai import OpenAIBackend

    return OpenAIBackend(settings)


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
    return {name: FACTORIES[name](settings) for name in settings.backends if available(name)}
