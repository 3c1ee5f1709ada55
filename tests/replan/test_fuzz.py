"""Schemathesis over the Re-Plan OpenAPI (the fuzzing tier's helper): no generated request gets a 5xx."""

from __future__ import annotations

import pytest
from robogpt_replan.main import create_app
from robogpt_replan.settings import ReplanSettings
from tests.fuzz.test_openapi_no_5xx import fuzz


@pytest.mark.usefixtures("service")  # the model, loaded once
def test_replan_no_5xx():
    assert fuzz(create_app(ReplanSettings())) > 50
