"""`robogpt train planner --lora` on tiny models built here (tests/planner/tiny_lm.py), on CPU: a few
steps run and save an adapter that the hf backend loads, a resumed run continues from its saved step
to the weights of an uninterrupted one, gradient accumulation keeps the update, the schedule warms
up and decays, chat templates shape the training examples, and the output never goes into the
package."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest
from robogpt_planner.backends.hf import HFBackend
from robogpt_planner.match import Matcher
from robogpt_planner.settings import PlannerSettings
from robogpt_shared.contracts.planner import PlanRequest

from tests.planner import tiny_lm

pytest.importorskip("peft", reason="peft (the planner's `lora` extra) is not installed")
torch = pytest.importorskip("torch")

from robogpt_planner.training.lora import PACKAGE_DIR, LoraConfig, optimizer_steps, train_lora

# no dropout (the tiny Llama has none either, as Llama-7B): runs that see the same data are comparable
EXACT = {"dropout": 0.0, "warmup": 0.0, "lr": 1e-3, "save_steps": 2, "threads": 1}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    """12 rows of the planning dataset's format: the two memorised instructions, 6 times each."""
    rows = [{"instruction": i, "steps": [], "plan": [s.text for s in p]} for i, p in tiny_lm.MEMORISED.items()] * 6
    path = tmp_path_factory.mktemp("planning") / "planning.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


@pytest.fixture(scope="module")
def planner_gpt2(tmp_path_factory) -> Path:
    torch.set_num_threads(1)
    return tiny_lm.build(tmp_path_factory.mktemp("gpt2"))


@pytest.fixture(scope="module")
def random_llama(tmp_path_factory) -> Path:
    """Untrained (losses ~6, so updates are large and comparable), dropout-free."""
    return tiny_lm.build(tmp_path_factory.mktemp("llama"), steps=0, arch="llama")


def adapter(folder: Path) -> dict:
    from safetensors.torch import load_file

    return load_file(folder / "adapter_model.safetensors")


def same(a: dict, b: dict, atol: float = 1e-6) -> bool:
    return a.keys() == b.keys() and all(torch.allclose(a[k], b[k], atol=atol, rtol=0) for k in a)


async def test_a_few_steps_save_an_adapter_the_hf_backend_plans_with(tmp_path, dataset, planner_gpt2):
    losses = []
    info = train_lora(dataset, planner_gpt2, tmp_path / "adapter",
                      LoraConfig(max_steps=3, batch_size=2, grad_accum=1, lr=1e-4, target_modules=("c_attn",)),
                      progress=lambda step, total, loss: losses.append((step, total, loss)))
    assert info["steps"] == 3 and [s for s, _, _ in losses] == [1, 2, 3] and all(t == 3 for _, t, _ in losses)
    assert all(0 < loss < 1 for _, _, loss in losses)  # the base already knows the plans
    assert info["device"] == "cpu" and info["dtype"] == "float32" and not info["chat_template"]
    assert json.loads((tmp_path / "adapter/adapter_config.json").read_text())["r"] == 8
    assert json.loads((tmp_path / "adapter/training.json").read_text())["steps"] == 3
    assert (tmp_path / "adapter/checkpoints/checkpoint-3").is_dir()
    hf = HFBackend(PlannerSettings(hf_model_path=planner_gpt2, hf_adapter_path=tmp_path / "adapter"), Matcher())
    await hf.warmup()
    assert hf.model.endswith(f"+lora:{tmp_path / 'adapter'}")
    for instruction, plan in tiny_lm.MEMORISED.items():
        assert (await hf.plan(PlanRequest(instruction=instruction, options={"max_new_tokens": 160}))).steps == plan


class Crash(Exception):
    pass


def test_an_interrupted_run_resumes_from_its_saved_step_to_the_same_weights(tmp_path, dataset, random_llama):
    cfg = LoraConfig(batch_size=4, grad_accum=1, epochs=2, **EXACT)  # 6 steps, checkpoints at 2, 4, 6
    whole = train_lora(dataset, random_llama, tmp_path / "whole", cfg)

    def crash_at_3(step, total, loss):
        if step == 3:
            raise Crash

    with pytest.raises(Crash):
        train_lora(dataset, random_llama, tmp_path / "cut", cfg, progress=crash_at_3)
    seen = []
    resumed = train_lora(dataset, random_llama, tmp_path / "cut", cfg, progress=lambda s, t, loss: seen.append(s))
    assert seen == [3, 4, 5, 6] and resumed["resumed_from"] == 2 and resumed["steps"] == whole["steps"] == 6
    assert same(adapter(tmp_path / "cut"), adapter(tmp_path / "whole"))
    with pytest.raises(ValueError, match="resume it, or remove"):
        train_lora(dataset, random_llama, tmp_path / "cut", cfg, resume=False)


def test_gradient_accumulation_makes_the_same_updates_as_a_larger_batch(tmp_path, dataset, random_llama):
    runs = {}
    for batch, accum in ((4, 1), (2, 2), (1, 4), (2, 1)):
        out = tmp_path / f"b{batch}a{accum}"
        losses = []
        info = train_lora(dataset, random_llama, out, LoraConfig(batch_size=batch, grad_accum=accum, **EXACT),
                          progress=lambda s, t, loss, losses=losses: losses.append(loss))
        runs[batch, accum] = (info["steps"], losses, adapter(out))
    steps, losses, weights = runs[4, 1]
    assert steps == 3 == optimizer_steps(12, LoraConfig(batch_size=4, grad_accum=1))
    for key in ((2, 2), (1, 4)):  # 4 examples per update, whether 1 x 4, 2 x 2 or 4 x 1
        assert runs[key][0] == 3
        assert runs[key][1] == pytest.approx(losses, rel=1e-5)
        assert same(runs[key][2], weights)
    assert runs[2, 1][0] == 6 and not same(runs[2, 1][2], weights, atol=1e-4)  # 2 per update: another run


def test_the_schedule_warms_up_then_decays(tmp_path, dataset, random_llama):
    cfg = LoraConfig(batch_size=1, grad_accum=1, lr=1e-3, warmup=0.25, max_steps=8, save_steps=8, dropout=0.0)
    train_lora(dataset, random_llama, tmp_path / "a", cfg)
    state = json.loads((tmp_path / "a/checkpoints/checkpoint-8/trainer_state.json").read_text())
    lrs = [h["learning_rate"] for h in state["log_history"] if "learning_rate" in h]
    # the rate each step used: 2 warm-up steps from 0 (transformers' warm-up) to the peak, then cosine towards 0
    assert len(lrs) == 8 and lrs[0] < lrs[1] < lrs[2] == pytest.approx(1e-3)
    assert all(a > b for a, b in itertools.pairwise(lrs[2:])) and lrs[-1] < 1e-4


async def test_chat_template_shapes_training_and_the_adapter_serves_it(tmp_path, dataset):
    from robogpt_planner.training.lora import _Examples
    from transformers import AutoTokenizer

    base = tiny_lm.build(tmp_path / "chat", chat=True)
    tok = AutoTokenizer.from_pretrained(base)
    item = _Examples([json.loads(dataset.read_text().splitlines()[0])], tok, 512).items[0]
    cut = item["labels"].count(-100)
    assert tok.decode(item["input_ids"][:cut]).endswith("### Plan:\n<eos>\n<|assistant|>\n")  # the prompt
    assert tok.decode(item["input_ids"][cut:]).startswith("find a apple\n")  # the target, learnt
    assert tok.decode(item["input_ids"][cut:]).endswith("<eos>\n")  # ... to its end of turn
    info = train_lora(dataset, base, tmp_path / "adapter",
                      LoraConfig(max_steps=2, batch_size=2, grad_accum=1, lr=1e-4, target_modules=("c_attn",)))
    assert info["chat_template"]

    hf = HFBackend(PlannerSettings(hf_model_path=base, hf_adapter_path=tmp_path / "adapter"), Matcher())
    await hf.warmup()
    for instruction, plan in tiny_lm.MEMORISED.items():
        assert (await hf.plan(PlanRequest(instruction=instruction, options={"max_new_tokens": 160}))).steps == plan


def test_too_long_examples_are_left_out_not_cut(tmp_path, dataset, random_llama):
    with pytest.raises(ValueError, match="no example"):
        train_lora(dataset, random_llama, tmp_path / "a", LoraConfig(max_tokens=8))


def test_the_adapter_never_goes_into_the_package(tmp_path, dataset, random_llama):
    for out in (PACKAGE_DIR / "weights", PACKAGE_DIR / "weights" / "lora", PACKAGE_DIR):
        with pytest.raises(ValueError, match="inside the planner package"):
            train_lora(dataset, random_llama, out, LoraConfig(max_steps=1))
    assert not (PACKAGE_DIR / "weights" / "lora").exists()


def test_cli_lora_needs_an_out_folder_and_has_its_own_defaults(tmp_path, dataset, random_llama):
    from robogpt_cli.commands import train
    from typer.testing import CliRunner

    runner = CliRunner()

    def said(r) -> str:  # the error box's text, unwrapped
        return " ".join(r.output.replace("│", " ").split())

    base = ["planner", "--lora", "--hf-model", str(random_llama), "--data", str(dataset)]
    r = runner.invoke(train.app, base)
    assert r.exit_code != 0 and "--lora needs --out" in said(r)
    r = runner.invoke(train.app, [*base, "--out", str(PACKAGE_DIR / "weights")])
    assert r.exit_code != 0 and "inside the planner package" in said(r)
    r = runner.invoke(train.app, ["planner", "--data", str(dataset), "--grad-accum", "2"])
    assert r.exit_code != 0 and "--grad-accum: only with --lora" in said(r)
    options = ["--out", str(tmp_path / "a"), "--batch-size", "2", "--grad-accum", "2", "--schedule", "linear",
               "--device", "cpu", "--dtype", "float32"]
    r = runner.invoke(train.app, [*base, *options, "--max-steps", "2"])
    assert r.exit_code == 0, r.output
    written = json.loads((tmp_path / "a/training.json").read_text())
    assert written["steps"] == 2 and written["device"] == "cpu"
    config = written["config"]
    assert (config["lr"], config["epochs"], config["grad_accum"], config["schedule"]) == (2e-4, 1, 2, "linear")
    assert (tmp_path / "a/adapter_model.safetensors").exists()
    r = runner.invoke(train.app, [*base, *options, "--max-steps", "3"])  # resumed (the default): 1 more step
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "a/training.json").read_text())["resumed_from"] == 2
