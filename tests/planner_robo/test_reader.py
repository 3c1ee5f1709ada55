"""The slot reader: its blocks are MiniLM's layers, it trains and resumes to the same weights, it
round-trips through float16 safetensors, and its fused reading steers the first goal."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from robogpt_planner.model.constrained_decode import (
    NoValidPlan,
    alfred_like,
    decode,
    decode_batch,
    fuse,
    read_once,
)
from robogpt_planner.model.fusion import Fusion, mix, template_prior
from robogpt_planner.model.network import NetConfig
from robogpt_planner.model.predictor import RoboModel, one_sentence
from robogpt_planner.model.program import MRECEPS, TASKS, slot_sizes, vocab
from robogpt_planner.model.reader import READER_SLOTS, ReaderConfig, SlotReader
from robogpt_planner.model.weights import READERS, load_readers, save_readers
from robogpt_planner.plan_validator import validate
from robogpt_planner.training.train import TrainConfig, train
from robogpt_planner.training.train_reader import (
    CHECKPOINT,
    ReaderTrainConfig,
    read_reader_examples,
    train_reader,
)
from robogpt_shared.plan import Goal, TaskType


def random_net(seed: int):
    """A decoder with large random weights: sharp, arbitrary preferences (as in test_decode)."""
    from robogpt_planner.model.network import PlannerNet

    torch.manual_seed(seed)
    net = PlannerNet(NetConfig(d_model=64, n_heads=2, n_layers=1, d_ff=64, d_kv=32), torch.randn(len(vocab().types), 384))
    for p in net.parameters():
        torch.nn.init.normal_(p, std=0.5)
    return net.eval()


CFG = ReaderTrainConfig(seed=1, epochs=2, batch_size=4, warmup_steps=2, checkpoint_every=2, max_steps=6)


def test_reader_blocks_compute_what_minilm_layers_compute(encoder) -> None:
    reader = SlotReader(ReaderConfig(n_layers=3))
    reader.init_from_minilm(encoder.model.state_dict())
    reader.eval()
    items = [("Put a washed mug in the coffee maker.", None), ("Slice the apple.", ["Go to the counter.", "Pick up the knife."])]
    (low, last), pad = encoder.hidden(items, [3, 6])
    x = low
    with torch.no_grad():
        for block in reader.blocks:
            x = block(x, pad)
    assert (x - last)[~pad].abs().max() < 1e-4
    # and the decoder's states are the same with or without the hidden-state pass
    assert np.allclose(encoder.encode(items[:1])[0], last[0, : int((~pad[0]).sum())].numpy(), atol=1e-5)


def test_fuse_mixes_and_renormalises() -> None:
    rng = np.random.default_rng(0)
    lp = {s: np.log(rng.dirichlet(np.ones(n))) for s, n in slot_sizes().items()}
    prior = {s: np.log(rng.dirichlet(np.ones(slot_sizes()[s]))) for s in READER_SLOTS}
    assert all(np.allclose(fuse(lp, prior, 0.0)[s], lp[s]) for s in lp)
    one = fuse(lp, prior, 1.0)
    assert all(np.allclose(one[s], prior[s]) for s in READER_SLOTS)
    assert np.allclose(one["count"], lp["count"])  # slots the reader does not read stay the decoder's
    half = fuse(lp, prior, 0.5)
    assert all(np.isclose(np.exp(half[s]).sum(), 1.0) for s in READER_SLOTS)


def sure(n: int, i: int) -> np.ndarray:
    out = np.full(n, -30.0)
    out[i] = 0.0
    return out


def test_a_confident_prior_sets_an_alfred_first_goal_and_leaves_programs_alone() -> None:
    v, sizes = vocab(), slot_sizes()
    prior = {"task": sure(sizes["task"], TASKS.index(TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP.value)),
             "object": sure(sizes["object"], v.index("Pencil")), "sliced": sure(2, 0),
             "parent": sure(sizes["parent"], v.index("Desk")), "mrecep": sure(sizes["mrecep"], MRECEPS.index("Mug")),
             "toggle": sure(sizes["toggle"], 0)}
    want = Goal(TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP, "Pencil", "Desk", mrecep="Mug")
    steered = kept = rewritten = 0
    for seed in range(60):  # 3 of these 60 random decoders read one plain goal
        net = random_net(seed)
        states = np.random.default_rng(seed).normal(size=(12, 384)).astype(np.float32)
        try:
            plain = decode(net, states)
        except NoValidPlan:
            continue
        try:
            fused = read_once(net, states, prior, 0.95)  # the fused reading itself
        except NoValidPlan:  # a later goal of the random program breaks a rule: the plain plan stands
            assert decode(net, states, prior, 0.95) == plain
            continue
        first = fused.goals[0]  # the prior's slots; count and container stay the decoder's
        assert (first.task_type, first.object, first.parent, first.mrecep, first.sliced) == (
            want.task_type, want.object, want.parent, want.mrecep, want.sliced)
        assert validate(fused.steps) is None
        steered += 1
        out = decode(net, states, prior, 0.95)
        if not alfred_like(plain):  # a program, not one ALFRED goal: the decoder's own
            assert out == plain
            kept += 1
            # unless the goal text, read alone, is known to be one plain goal: then the prior's
            assert decode_batch(net, [states], [prior], [0.95], one_goal=[True])[0].goals == [want]
        else:  # one plain goal, the prior's, whatever count or container the decoder would add
            assert out.goals == [want] and validate(out.steps) is None
            rewritten += 1
    assert steered and kept and rewritten


def test_only_one_sentence_goals_are_fused() -> None:
    assert one_sentence("Put a washed mug in the coffee maker.")
    assert one_sentence("put two pencils on the desk, then look at the clock")
    assert not one_sentence("The apple has already been cut into slices. Put one slice in the fridge.")
    assert not one_sentence("There is no sink; rinse the soap in the tub.")


def run(work: Path, data: Path, encoder, stop_at: int | None = None) -> SlotReader:
    class Stop(Exception):
        pass

    def progress(step: int, total: int, loss: float) -> None:
        if stop_at is not None and step == stop_at:
            raise Stop

    try:
        reader, info = train_reader(data, work, steps=False, cfg=CFG, reader_cfg=ReaderConfig(n_layers=1),
                                    encoder=encoder, log=lambda _: None, progress=progress)
    except Stop:
        return None
    assert info["steps"] == 6
    return reader


def test_reader_training_resumes_to_the_same_weights(tmp_path: Path, tiny_dataset: Path, encoder) -> None:
    assert read_reader_examples(tiny_dataset, steps=False) and read_reader_examples(tiny_dataset, steps=True)
    straight = run(tmp_path / "a", tiny_dataset, encoder)
    assert run(tmp_path / "b", tiny_dataset, encoder, stop_at=3) is None
    assert (tmp_path / "b" / CHECKPOINT).exists()
    resumed = run(tmp_path / "b", tiny_dataset, encoder)
    a, b = straight.state_dict(), resumed.state_dict()
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    start = SlotReader(ReaderConfig(n_layers=1))
    start.init_from_minilm(encoder.model.state_dict())
    assert not torch.equal(start.blocks[0].q.weight, straight.blocks[0].q.weight)  # it did learn


def test_readers_round_trip_and_the_model_uses_them(tmp_path: Path, tiny_dataset: Path, encoder) -> None:
    out = tmp_path / "w"
    train(tiny_dataset, tmp_path / "cache", out, tmp_path / "work", encoder=encoder, log=lambda _: None,
          cfg=TrainConfig(seed=0, epochs=1, batch_size=8, warmup_steps=2, threads=1, max_steps=4),
          net_cfg=NetConfig(d_model=64, n_heads=2, n_layers=1, d_ff=128, d_kv=32))
    assert load_readers(out) == ({}, {})
    reader = SlotReader(ReaderConfig(n_layers=2))
    reader.init_from_minilm(encoder.model.state_dict())
    reader.eval()
    fusion = {"goal": Fusion(alpha=0.6, reader_share=1.0), "steps": Fusion(alpha=0.5, reader_share=0.0)}
    save_readers({"goal": (reader, {"steps": 0})}, fusion, out)
    assert (out / READERS).exists()
    readers, loaded_fusion = load_readers(out)
    assert set(readers) == {"goal"} and loaded_fusion == fusion
    a, b = reader.state_dict(), readers["goal"].state_dict()
    assert all(torch.allclose(a[k].float(), b[k], atol=1e-2, rtol=1e-2) for k in a)
    model = RoboModel(out, encoder=encoder)
    text = "Put a clean mug in the coffee machine."
    states, prior, alpha = model.read(text, None)
    assert prior is not None and alpha == 0.6 and set(prior) == set(READER_SLOTS)
    assert np.allclose(states, encoder.encode([(text, None)])[0], atol=1e-5)
    # goal + steps: no reader, so the prior is the template's alone
    _, prior, alpha = model.read(text, ["Go to the sink."])
    assert alpha == 0.5 and np.allclose(prior["object"], template_prior(model.template.scores(text, ["Go to the sink."]),
                                                                         3.0)["object"], equal_nan=True)
    assert vocab().types[int(np.nanargmax(prior["object"]))] == "Mug"
    try:
        pred = model.predict(text)
    except NoValidPlan:
        return
    assert validate(pred.steps) is None


def test_template_prior_is_a_distribution_over_the_decoder_slots() -> None:
    scores = {"task_type": {"pick_heat_then_place_in_recep": 1.0, "pick_and_place_simple": -1.0},
              "object": {"Apple": 0.5, "Egg": 0.4}, "sliced": {"True": 0.2, "False": -0.2},
              "parent": {"CounterTop": 1.0, "None": 0.0}, "mrecep": {"None": 1.0, "Bowl": -1.0},
              "toggle": {"None": 1.0, "DeskLamp": -1.0}}
    prior = template_prior(scores, 2.0)
    assert set(prior) == set(READER_SLOTS)
    for s, lp in prior.items():  # NaN: a value the template never saw, no opinion
        assert lp.shape == (slot_sizes()[s],) and np.isclose(np.nansum(np.exp(lp)), 1.0)
    assert np.isnan(prior["object"][vocab().index("AppleSliced")])
    assert TASKS[int(np.nanargmax(prior["task"]))] == "pick_heat_then_place_in_recep"
    assert int(np.nanargmax(prior["sliced"])) == 1
    assert np.isclose(prior["object"][vocab().index("Apple")] - prior["object"][vocab().index("Egg")], 0.2)
    reader = {s: np.full_like(v, -np.log(len(v))) for s, v in prior.items()}
    half = mix(reader, prior, Fusion(alpha=0.5, reader_share=0.5))
    apple, sliced = vocab().index("Apple"), vocab().index("AppleSliced")
    assert np.isclose(half["object"][apple], 0.5 * reader["object"][apple] + 0.5 * prior["object"][apple])
    assert half["object"][sliced] == reader["object"][sliced]  # the template has no opinion there
    lp = {s: np.log(np.full(n, 1.0 / n)) for s, n in slot_sizes().items()}
    fused = fuse(lp, prior, 0.5)
    assert np.isfinite(fused["object"]).all() and np.isclose(np.exp(fused["object"]).sum(), 1.0)
    assert mix(None, None, Fusion(alpha=0.5)) is None
    with pytest.raises(ValueError):
        Fusion(alpha=1.5)


def test_the_task_prior_counts_the_template_word_on_the_slots_each_task_leaves_empty() -> None:
    # the task classifier leans to the movable receptacle, but the template is sure there is none
    scores = {"task_type": {"pick_and_place_with_movable_recep": 0.5, "pick_and_place_simple": 0.3,
                            "look_at_obj_in_light": -1.0},
              "object": {"Mug": 1.0}, "sliced": {"False": 1.0, "True": -1.0},
              "parent": {"Dresser": 1.0, "None": -1.0}, "mrecep": {"None": 1.0, "Plate": -0.6},
              "toggle": {"None": 1.0, "DeskLamp": -1.0}}
    task = dict(zip(TASKS, template_prior(scores, 1.0)["task"], strict=True))
    # simple: 0.3 + parent 1.0 + no mrecep 1.0 + no lamp 1.0; movable: 0.5 + 1.0 - 0.6 + 1.0; look: -1 - 1 + 1 - 1
    assert np.isclose(task["pick_and_place_simple"] - task["pick_and_place_with_movable_recep"], 3.3 - 1.9)
    assert np.isclose(task["pick_and_place_simple"] - task["look_at_obj_in_light"], 3.3 + 2.0)
    assert np.isnan(task["pick_heat_then_place_in_recep"]) and np.isnan(task["END"])


def test_unknown_reader_kind_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown reader kind"):
        save_readers({"other": (SlotReader(ReaderConfig(n_layers=1)), {})}, {}, tmp_path)
