"""The training path on a few examples: it runs, saves loadable weights, and resumes exactly."""

from __future__ import annotations

from pathlib import Path

import pytest
from robogpt_planner.model.network import NetConfig
from robogpt_planner.model.predictor import RoboModel
from robogpt_planner.model.weights import CONFIG, WEIGHTS, WeightsError, load_weights
from robogpt_planner.training.train import CHECKPOINT, TrainConfig, train
from safetensors.torch import load_file

SMALL = NetConfig(d_model=64, n_heads=2, n_layers=1, d_ff=128, d_kv=32)
CFG = TrainConfig(seed=3, epochs=2, batch_size=8, warmup_steps=2, checkpoint_every=2, threads=1, max_steps=6)


class Stop(Exception):
    pass


def run(tmp: Path, data: Path, encoder, cache: Path, stop_at: int | None = None):
    def progress(step: int, total: int, loss: float) -> None:
        if stop_at is not None and step == stop_at:
            raise Stop

    return train(data, cache, tmp / "w", tmp / "work", cfg=CFG, net_cfg=SMALL, encoder=encoder,
                 log=lambda _: None, progress=progress)


def test_training_runs_saves_and_resumes_to_the_same_weights(tmp_path: Path, tiny_dataset: Path, encoder) -> None:
    cache = tmp_path / "cache"
    straight = run(tmp_path / "a", tiny_dataset, encoder, cache)
    assert straight.steps == 6
    with pytest.raises(Stop):
        run(tmp_path / "b", tiny_dataset, encoder, cache, stop_at=3)
    assert (tmp_path / "b/work" / CHECKPOINT).exists()
    resumed = run(tmp_path / "b", tiny_dataset, encoder, cache)
    assert resumed.steps == 6
    a, b = load_file(str(tmp_path / "a/w" / WEIGHTS)), load_file(str(tmp_path / "b/w" / WEIGHTS))
    assert a.keys() == b.keys()
    assert all((a[k] == b[k]).all() for k in a)
    assert (tmp_path / "a/w" / CONFIG).exists()


def test_trained_weights_load_and_plan(tmp_path: Path, tiny_dataset: Path, encoder) -> None:
    run(tmp_path, tiny_dataset, encoder, tmp_path / "cache")
    model = RoboModel(tmp_path / "w", encoder=encoder)
    try:
        pred = model.predict("Put a clean mug in the coffee machine.")
    except ValueError:  # NoValidPlan is a ValueError: allowed for an untrained net
        return
    assert pred.steps and pred.seconds > 0


def test_missing_weights_are_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(WeightsError, match="robogpt train planner"):
        load_weights(tmp_path)
