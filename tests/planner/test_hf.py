"""The hf backend on a tiny GPT-2 created by the test (no hub), with and without a LoRA adapter."""

import importlib.util

import pytest
from robogpt_planner.backends.hf import HFBackend
from robogpt_planner.main import create_app
from robogpt_planner.match import Matcher
from robogpt_planner.settings import PlannerSettings
from robogpt_shared.contracts.planner import (
    BackendUnavailable,
    InvalidModelOutput,
    PlanRequest,
    UnplannableInstruction,
)

from tests.planner import tiny_lm
from tests.support.ready import ready_client


@pytest.fixture(scope="session")
def tiny_model(tmp_path_factory):
    torch = pytest.importorskip("torch")
    torch.set_num_threads(1)
    return tiny_lm.build(tmp_path_factory.mktemp("tiny-gpt2"))


@pytest.fixture(scope="session")
def tiny_llama(tmp_path_factory):
    pytest.importorskip("torch").set_num_threads(1)
    return tiny_lm.build(tmp_path_factory.mktemp("tiny-llama"), arch="llama")


def backend(path, adapter=None) -> HFBackend:
    return HFBackend(PlannerSettings(hf_model_path=path, hf_adapter_path=adapter), Matcher())


async def test_tiny_model_plans_what_it_learned(tiny_model):
    hf = backend(tiny_model)
    await hf.warmup()
    assert hf.is_ready() and hf.model == str(tiny_model)
    for instruction, plan in tiny_lm.MEMORISED.items():
        result = await hf.plan(PlanRequest(instruction=instruction, options={"max_new_tokens": 160}))
        assert result.steps == plan, result.subgoals
        assert result.subgoals[0].startswith("find a")


async def test_llama_architecture_too(tiny_llama):
    hf = backend(tiny_llama)
    await hf.warmup()
    instruction, plan = next(iter(tiny_lm.MEMORISED.items()))
    assert (await hf.plan(PlanRequest(instruction=instruction, options={"max_new_tokens": 160}))).steps == plan


async def test_unfamiliar_text_is_a_clear_error_not_a_crash(tiny_model):
    hf = backend(tiny_model)
    await hf.warmup()
    try:
        result = await hf.plan(PlanRequest(instruction="Wxyz qq", options={"max_new_tokens": 40}))
    except (InvalidModelOutput, UnplannableInstruction):
        return
    assert result.steps  # if the tiny model happens to write something Match reads, it is valid


@pytest.mark.skipif(importlib.util.find_spec("peft") is None, reason="peft not installed")
async def test_lora_adapter_loads(tiny_model, tmp_path):
    adapter = tiny_lm.build_lora(tiny_model, tmp_path / "lora")
    hf = backend(tiny_model, adapter)
    await hf.warmup()
    assert "+lora:" in hf.model
    instruction, plan = next(iter(tiny_lm.MEMORISED.items()))
    assert (await hf.plan(PlanRequest(instruction=instruction, options={"max_new_tokens": 160}))).steps == plan


async def test_missing_paths_are_unavailable(tmp_path):
    for hf in (backend(None), backend(tmp_path / "nope"), backend(tmp_path, tmp_path / "no-adapter")):
        with pytest.raises(BackendUnavailable):
            await hf.warmup()
        assert not hf.is_ready() and hf.not_ready_reason()


def test_api_hf_path_that_does_not_exist_is_503(tmp_path):
    settings = PlannerSettings(backends=["template", "hf"], default_backend="template",
                               hf_model_path=tmp_path / "missing", match_embeddings=False)
    c = ready_client(create_app(settings))
    try:
        r = c.post("/plan", json={"instruction": "Put a washed apple in the fridge.", "backend": "hf"})
        assert r.status_code == 503 and r.json()["error"]["code"] == "backend_unavailable"
        assert "does not exist" in r.json()["error"]["message"]
        hf = next(b for b in c.get("/backends").json()["backends"] if b["name"] == "hf")
        assert not hf["ready"] and "does not exist" in hf["detail"]
        assert c.post("/plan", json={"instruction": "Put a washed apple in the fridge."}).status_code == 200
    finally:
        c.__exit__(None, None, None)


def test_api_serves_the_tiny_model(tiny_model):
    settings = PlannerSettings(backends=["template", "hf"], default_backend="template",
                               hf_model_path=tiny_model, match_embeddings=False)
    c = ready_client(create_app(settings))
    try:
        for _ in range(200):
            if next(b for b in c.get("/backends").json()["backends"] if b["name"] == "hf")["ready"]:
                break
            __import__("time").sleep(0.05)
        instruction, plan = next(iter(tiny_lm.MEMORISED.items()))
        r = c.post("/plan", json={"instruction": instruction, "backend": "hf", "options": {"max_new_tokens": 160}})
        assert r.status_code == 200, r.text
        assert r.json()["backend"] == "hf" and r.json()["model"] == str(tiny_model)
        assert [f"{s['action']} {s['object']}" for s in r.json()["plan"]] == [s.text for s in plan]
    finally:
        c.__exit__(None, None, None)
