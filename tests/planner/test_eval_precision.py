"""Precision and refusal rate in the plan evaluation (training/evaluate.py, `robogpt plan eval`), on a
fake backend whose answer to each instruction is fixed: the reference plan, a wrong plan, a 422
refusal or a 503 failure."""

from __future__ import annotations

import asyncio
import json
from collections.abc import Sequence

import pytest
from robogpt_cli.commands.plan import app
from robogpt_planner.backends.base import BackendPlan, plan_each
from robogpt_planner.service import PlannerService
from tests.planner.fake_backend import AlwaysReady
from robogpt_planner.training.evaluate import evaluate
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.planner import BackendUnavailable, PlanRequest, UnplannableInstruction
from robogpt_shared.kit.errors import ServiceError
from typer.testing import CliRunner

RIGHT = [{"action": "Navigate", "object": "Apple"}, {"action": "Pickup", "object": "Apple"},
         {"action": "Navigate", "object": "CounterTop"}, {"action": "Put", "object": "Apple"}]
WRONG = [{"action": "Navigate", "object": "Apple"}, {"action": "Pickup", "object": "Apple"},
         {"action": "Navigate", "object": "DiningTable"}, {"action": "Put", "object": "Apple"}]

# instruction -> what the fake backend does; every record's reference is RIGHT
ANSWERS = {
    "a right": "right", "a wrong": "wrong", "a refused": "refuse",
    "b right": "right", "b down": "fail", "b refused": "refuse",
    "c refused": "refuse",
}
RECORDS = [{"category": k.split()[0], "instruction": k, "plan": RIGHT} for k in ANSWERS]


class FakeBackend(AlwaysReady):
    model = "fake@1"

    async def plan(self, request: PlanRequest) -> BackendPlan:
        what = ANSWERS[request.instruction]
        if what == "refuse":
            raise UnplannableInstruction("no valid plan for this instruction")
        if what == "fail":
            raise BackendUnavailable("model server down")
        return BackendPlan(steps=[PlanStep.model_validate(s) for s in (RIGHT if what == "right" else WRONG)])

    async def plan_batch(self, requests: Sequence[PlanRequest]) -> list[BackendPlan | ServiceError]:
        return await plan_each(self, requests)


def fake_service() -> PlannerService:
    return PlannerService({"fake": FakeBackend()}, default="fake", micro_batch=1)


def test_precision_and_refusals_overall_and_per_category():
    out = asyncio.run(evaluate(fake_service(), RECORDS)).as_dict()
    # 7 records: 3 plans returned (2 right), 3 refused (422), 1 failed (503)
    assert (out["n"], out["correct"], out["returned"], out["refused"], out["failed"]) == (7, 2, 3, 3, 1)
    assert out["hlp_acc"] == pytest.approx(2 / 7)
    assert out["precision"] == pytest.approx(2 / 3)
    assert out["refusal_rate"] == pytest.approx(3 / 7)
    a, b, c = (out["per_type"][k] for k in "abc")
    assert (a["returned"], a["correct"], a["refused"], a["failed"]) == (2, 1, 1, 0)
    assert a["precision"] == pytest.approx(0.5) and a["refusal_rate"] == pytest.approx(1 / 3)
    assert (b["returned"], b["correct"], b["refused"], b["failed"]) == (1, 1, 1, 1)
    assert b["precision"] == 1.0 and b["hlp_acc"] == pytest.approx(1 / 3)
    assert c["precision"] is None and c["refusal_rate"] == 1.0  # nothing returned: no precision
    assert out["errors"] == {"unplannable_instruction": 3, "backend_unavailable": 1}


def test_cli_reports_precision_in_json_and_text(tmp_path, monkeypatch):
    import robogpt_planner.main

    monkeypatch.setattr(robogpt_planner.main, "build_service", lambda settings: fake_service())
    path = tmp_path / "set.jsonl"
    path.write_text("\n".join(json.dumps(r) for r in RECORDS) + "\n")
    runner = CliRunner()

    r = runner.invoke(app, ["eval", str(path), "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["backend"] == "fake" and out["precision"] == pytest.approx(2 / 3)
    assert out["per_type"]["c"]["precision"] is None and out["per_type"]["a"]["refused"] == 1

    r = runner.invoke(app, ["eval", str(path)], terminal_width=200)
    assert r.exit_code == 0, r.output
    assert "precision 66.7% (2/3 returned)" in r.output
    assert "refused 42.9% (3)" in r.output
    assert "n/a (0/0)" in r.output  # category c: every instruction refused
