"""Planner fixtures: the shipped template classifiers, loaded once per session."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient
from robogpt_planner.backends.template import TemplateBackend
from robogpt_planner.main import create_app
from robogpt_planner.settings import PlannerSettings
from tests.support.ready import ready_client


@pytest.fixture(scope="session")
def template() -> TemplateBackend:
    settings = PlannerSettings()
    backend = TemplateBackend(settings.template_goal_model, settings.template_steps_model)
    asyncio.run(backend.warmup())
    return backend


@pytest.fixture(scope="session")
def client() -> Iterator[TestClient]:
    """The app with the template (default) and hf/openai registered but not configured."""
    settings = PlannerSettings(backends=["template", "hf", "openai"], default_backend="template")
    c = ready_client(create_app(settings))
    yield c
    c.__exit__(None, None, None)
