"""Shared fixtures: the real MiniLM encoder (offline package) and a tiny built dataset."""

from __future__ import annotations

from pathlib import Path

import pytest
from robogpt_planner.model.encoder import TextEncoder
from robogpt_planner.training.dataset import templates
from robogpt_planner.training.dataset.build import build

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def encoder() -> TextEncoder:
    return TextEncoder()


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("planning")
    counts = dict.fromkeys(templates.CATEGORIES, 3) | {"robust": 3}
    build(ROOT / "data/alfred/alfred_train.jsonl.zst", out, seed=0, counts=counts, limit_alfred=12)
    return out / "planning.jsonl"
