"""Templated categories, noisy rewrites, and the dataset build (JSONL + card)."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest
from robogpt_planner.model.program import goal_from_dict
from robogpt_planner.training.dataset import noise, templates
from robogpt_planner.training.dataset.build import build, check
from robogpt_planner.training.dataset.card import render
from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import expand_all

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def scenes() -> templates.Scenes:
    return templates.Scenes()


def draw(category: str, scenes, n: int = 60, seed: int = 1):
    rng = random.Random(seed)
    return [templates.GENERATORS[category](scenes, rng) for _ in range(n)]


def test_every_templated_example_passes_the_validator(scenes) -> None:
    for category in templates.CATEGORIES:
        for text, goals in draw(category, scenes):
            assert text.strip() and check(goals) is None, (category, text)


def test_category_shapes(scenes) -> None:
    for _, goals in draw("quantity", scenes):
        assert len(goals) == 1 and 3 <= goals[0].repeats <= 5
    for _, goals in draw("hidden", scenes):
        assert goals[0].container in load_ontology().openable
    for _, goals in draw("compound", scenes):
        assert 2 <= len(goals) <= 3
    for _, goals in draw("long", scenes):
        assert len(expand_all(goals)) >= 25
    prefixed = [g for _, goals in draw("prefix", scenes, 120) for g in goals]
    assert any(g.heat_source == "StoveBurner" for g in prefixed)
    assert any(g.basin == "BathtubBasin" for g in prefixed)
    assert any(g.toggle == "FloorLamp" for g in prefixed)
    assert any(g.object.endswith("Sliced") and not g.sliced for g in prefixed)


def test_scene_goals_use_only_what_the_scene_holds(scenes) -> None:
    rng = random.Random(3)
    for _ in range(100):
        scene = scenes.draw(rng)
        g = templates.sample_goal(scenes, rng, templates.T.PICK_AND_PLACE_SIMPLE, scene)
        if g is not None:
            assert g.object in scene and g.parent in scene


def test_same_seed_same_examples(scenes) -> None:
    assert draw("long", scenes, 10, seed=5) == draw("long", scenes, 10, seed=5)
    assert draw("long", scenes, 10, seed=5) != draw("long", scenes, 10, seed=6)


def test_noise_changes_the_text_not_the_meaning() -> None:
    rng = random.Random(0)
    seen = set()
    for _ in range(200):
        text, kind = noise.noisy("Put the washed apple in the fridge.", rng)
        assert text != "Put the washed apple in the fridge." and kind
        seen |= set(kind.split("+"))
    assert seen == {"typo", "polite", "lower", "nopunct"}
    assert noise.typo("fridge", random.Random(1)) != "fridge"


def test_build_writes_jsonl_report_and_card(tmp_path: Path) -> None:
    counts = dict.fromkeys(templates.CATEGORIES, 5) | {"robust": 5}
    report = build(ROOT / "data/alfred/alfred_train.jsonl.zst", tmp_path, seed=0, counts=counts, limit_alfred=20)
    rows = [json.loads(line) for line in (tmp_path / "planning.jsonl").read_text().splitlines()]
    assert len(rows) == report.total == 40 + 35
    assert sum(r["source"] == "alfred" for r in rows) == 40
    assert {r["category"] for r in rows} >= set(templates.CATEGORIES) | {"robust"}
    keys = {tuple(r) for r in rows}
    assert len(keys) == 1  # one schema for every row
    for r in rows:
        goals = [goal_from_dict({k: v for k, v in g.items() if v is not None}) for g in r["program"]]
        assert [s.text for s in expand_all(goals)] == r["plan"]
    data = json.loads((tmp_path / "report.json").read_text())
    card = render(data, "robogpt data build")
    assert "75 examples" in card and "| quantity | 5 |" in card


def test_build_output_loads_with_hf_datasets(tmp_path: Path) -> None:
    datasets = pytest.importorskip("datasets", reason="HF datasets is not installed in this environment")
    counts = dict.fromkeys(templates.CATEGORIES, 3) | {"robust": 3}
    build(ROOT / "data/alfred/alfred_train.jsonl.zst", tmp_path, seed=0, counts=counts, limit_alfred=10)
    ds = datasets.load_dataset("json", data_files=str(tmp_path / "planning.jsonl"), split="train")
    assert len(ds) == 20 + 21 and "program" in ds.column_names


def test_the_held_out_multigoal_file_holds_the_held_out_goal_only_compound_and_long(tmp_path: Path) -> None:
    from robogpt_planner.training.dataset import heldout
    from robogpt_planner.training.examples import is_holdout

    ids = [f"compound/{n}" for n in range(400)]
    held = {i for i in ids if is_holdout(i, 0.02)}
    assert 0 < len(held) < len(ids)
    plan = ["Navigate Apple", "Pickup Apple", "Navigate Fridge", "Open Fridge", "Put Apple", "Close Fridge"]
    rows = [{"id": i, "category": "compound", "instruction": "x", "steps": [], "plan": plan} for i in ids]
    long_id, quantity_id = (next(f"{c}/{n}" for n in range(10_000) if is_holdout(f"{c}/{n}", 0.02))
                            for c in ("long", "quantity"))
    # held out too, but with steps / of another category
    rows += [{"id": long_id, "category": "long", "instruction": "x", "steps": ["a step"], "plan": plan},
             {"id": quantity_id, "category": "quantity", "instruction": "x", "steps": [], "plan": plan}]
    path = tmp_path / "planning.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    got = heldout.records(path)
    assert {r["id"] for r in got} == held
    assert got[0]["plan"][3] == {"action": "Open", "object": "Fridge"}
