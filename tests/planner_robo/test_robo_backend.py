"""The `robo` backend: readiness follows the weights, missing weights are a clear 503, and every
answer is a valid plan or a 422."""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from robogpt_planner.backends.base import PlannerBackend
from robogpt_planner.backends.robo import RoboBackend, create, model_input
from robogpt_planner.main import create_app
from robogpt_planner.model import weights
from robogpt_planner.model.network import NetConfig
from robogpt_planner.plan_validator import validate
from robogpt_planner.settings import PlannerSettings
from robogpt_planner.training.train import TrainConfig, train
from robogpt_shared.contracts.planner import BackendUnavailable, PlanRequest, UnplannableInstruction


@pytest.fixture(scope="module")
def tiny_weights(tmp_path_factory: pytest.TempPathFactory, tiny_dataset: Path, encoder) -> Path:
    tmp = tmp_path_factory.mktemp("robo")
    train(tiny_dataset, tmp / "cache", tmp / "w", tmp / "work", encoder=encoder, log=lambda _: None,
          cfg=TrainConfig(seed=0, epochs=3, batch_size=8, warmup_steps=2, threads=1),
          net_cfg=NetConfig(d_model=64, n_heads=2, n_layers=1, d_ff=128, d_kv=32))
    return tmp / "w"


def test_it_is_a_planner_backend(tmp_path: Path) -> None:
    assert isinstance(RoboBackend(tmp_path), PlannerBackend)
    assert create(PlannerSettings()).weights_dir == weights.DEFAULT_DIR


def test_missing_weights_mean_unavailable_with_a_reason(tmp_path: Path) -> None:
    backend = RoboBackend(tmp_path)
    assert not backend.is_ready() and "loading" in backend.not_ready_reason()
    with pytest.raises(BackendUnavailable, match="robogpt train planner"):
        asyncio.run(backend.warmup())
    assert not backend.is_ready() and "robogpt train planner" in backend.not_ready_reason()
    with pytest.raises(BackendUnavailable):
        asyncio.run(backend.plan(PlanRequest(instruction="Put the apple in the fridge.")))


def test_the_decoder_reads_the_instruction_and_the_structure_the_prefix_too() -> None:
    instruction, text, steps = model_input(
        PlanRequest(instruction="Heat an egg.", prefix="There is no microwave.", steps=[" ", "go"]))
    assert instruction == "Heat an egg." and text == "There is no microwave. Heat an egg." and steps == ["go"]


def test_loaded_weights_answer_with_a_valid_plan_or_a_422(tiny_weights: Path) -> None:
    backend = RoboBackend(tiny_weights)
    asyncio.run(backend.warmup())
    assert backend.is_ready() and backend.not_ready_reason() is None and backend.model.startswith("robo-")
    requests = [PlanRequest(instruction=t) for t in (
        "Put a washed apple in the fridge.", "put teh mug in teh coffe machine plz", "asdf qwerty", "!!!",
        "Could you please place three pencils in the drawer? Thanks!", "Put the banana on the spaceship.")]
    results = asyncio.run(backend.plan_batch(requests))
    for r in results:
        if isinstance(r, UnplannableInstruction):
            assert r.status == 422
            continue
        assert not isinstance(r, Exception), r
        assert r.steps and validate(r.steps) is None and len(r.subgoals) == len(r.steps)


def test_app_reports_robo_not_ready_and_503_when_weights_are_missing(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(weights, "DEFAULT_DIR", tmp_path)
    settings = PlannerSettings(backends=["robo", "template"], default_backend="robo")
    with TestClient(create_app(settings)) as client:
        for _ in range(400):
            if client.get("/readyz").status_code == 200:
                break
            time.sleep(0.05)
        robo = next(b for b in client.get("/backends").json()["backends"] if b["name"] == "robo")
        assert robo["ready"] is False and "robogpt train planner" in robo["detail"]
        r = client.post("/plan", json={"instruction": "Put the apple in the fridge.", "backend": "robo"})
        assert r.status_code == 503 and r.json()["error"]["code"] == "backend_unavailable"
