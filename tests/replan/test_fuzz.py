"""Schemathesis over the Re-Plan OpenAPI (the fuzzing tier's helper): no generated request gets a 5xx."""

from __future__ import annotations

from robogpt_replan.main import create_app
from robogpt_replan.settings import ReplanSettings
from tests.fuzz.test_openapi_no_5xx import fuzz


def test_replan_no_5xx(service):  # noqa: ARG001  (service: the model is loaded once)
    assert fuzz(create_app(ReplanSettings())) > 50
