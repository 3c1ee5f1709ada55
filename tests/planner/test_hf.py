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


@pytest.fixture(scope="session")
def tiny_chat(tmp_path_factory):
    pytest.importorskip("torch").set_num_threads(1)
    return tiny_lm.build(tmp_path_factory.mktemp("tiny-chat"), chat=True)


def _outcome(result):
    """What a client sees of one result: the plan and subgoals, or the error's code and message."""
    if isinstance(result, Exception):
        return ("error", result.code, result.message)
    return (result.steps, result.subgoals)


@pytest.mark.parametrize("arch", ["gpt2", "llama"])
async def test_a_batch_is_one_generate_call_and_answers_what_one_by_one_answers(arch, tiny_model, tiny_llama):
    hf = backend(tiny_model if arch == "gpt2" else tiny_llama)
    await hf.warmup()
    short = {"max_new_tokens": 160}
    requests = [PlanRequest(instruction=i, options=short) for i in tiny_lm.MEMORISED]
    requests += [PlanRequest(instruction="Wxyz qq", options=short),  # a shorter prompt: left padding
                 PlanRequest(instruction=next(iter(tiny_lm.MEMORISED)), steps=["Go to the fridge."], options=short),
                 PlanRequest(instruction=next(iter(tiny_lm.MEMORISED)), options={"max_new_tokens": 12})]
    one_by_one = []
    for r in requests:
        try:
            one_by_one.append(await hf.plan(r))
        except (InvalidModelOutput, UnplannableInstruction) as exc:
            one_by_one.append(exc)
    calls = []
    generate = hf._generate
    hf._generate = lambda prompts, *a: calls.append(len(prompts)) or generate(prompts, *a)
    batch = await hf.plan_batch(requests)
    assert calls == [4, 1]  # one padded call per group of options
    assert [_outcome(b) for b in batch] == [_outcome(o) for o in one_by_one]
    assert [b.steps for b in batch[:2]] == list(tiny_lm.MEMORISED.values())


async def test_not_ready_batch_is_one_error_per_item(tmp_path):
    hf = backend(tmp_path / "nope")
    results = await hf.plan_batch([PlanRequest(instruction="Put a washed apple in the fridge.")] * 2)
    assert [type(r) for r in results] == [BackendUnavailable, BackendUnavailable]


async def test_chat_template_is_how_an_instruct_model_is_asked(tiny_chat):
    from robogpt_planner.backends.hf import prompt_ids, target_ids

    hf = backend(tiny_chat)
    await hf.warmup()
    tok = hf._tokenizer
    instruction, plan = next(iter(tiny_lm.MEMORISED.items()))
    request = PlanRequest(instruction=instruction, options={"max_new_tokens": 160})
    asked = []
    generate = hf._generate
    hf._generate = lambda prompts, *a: asked.extend(prompts) or generate(prompts, *a)
    assert (await hf.plan(request)).steps == plan
    text = tok.decode(asked[0])
    assert text.startswith("<|user|>\n### Instruction:\n" + instruction) and text.endswith("<eos>\n<|assistant|>\n")
    assert asked[0] == prompt_ids(tok, request)
    # what training teaches after that prompt: the subgoal lines, then the template's end of turn
    assert tok.decode(target_ids(tok, request, plan)).endswith("<eos>\n")
    assert tok.decode(target_ids(tok, request, plan)).startswith("find a apple\n")


async def test_without_a_chat_template_the_prompt_is_the_plain_text(tiny_model):
    from robogpt_planner.backends.hf import prompt_ids
    from robogpt_planner.prompt import text_prompt

    hf = backend(tiny_model)
    await hf.warmup()
    request = PlanRequest(instruction="Put a washed apple in the fridge.")
    assert hf._tokenizer.decode(prompt_ids(hf._tokenizer, request)) == text_prompt(request)
