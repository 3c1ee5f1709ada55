"""The dataset card keeps its Hugging Face front matter through `robogpt data build`, and the model
card beside the shipped planner weights states the figures of those weights."""

from __future__ import annotations

import json
import re
from pathlib import Path

import yaml
from typer.testing import CliRunner

from robogpt_cli.commands import data
from robogpt_planner.training.dataset.card import render, size_category

ROOT = Path(__file__).resolve().parents[2]
CARD = ROOT / "data/planning/README.md"
WEIGHTS = ROOT / "services/planner/robogpt_planner/weights"
DATASET_KEYS = {"pretty_name", "license", "language", "task_categories", "size_categories", "source_datasets"}


def split_card(text: str) -> tuple[dict, str]:
    assert text.startswith("---\n"), text[:80]
    meta, body = text[4:].split("\n---\n", 1)
    return yaml.safe_load(meta), body


def _num(text: str) -> int:
    return int(text.replace(",", ""))


def report_from_card(body: str) -> tuple[dict, str]:
    """The build report the card was written from, read back from its own tables."""
    seed = int(re.search(r"\(seed (\d+)\)", body).group(1))
    command = re.search(r"Built by `([^`]+)`", body).group(1)
    counts, candidates, rejected = {}, {}, {}
    table = body.split("## Counts per category", 1)[1].split("## Sources", 1)[0]
    for m in re.finditer(r"^\| (\w+) \| ([\d,]+) \| ([\d,]+) \| ([\d,]+) \|", table, re.M):
        counts[m[1]], candidates[m[1]], rejected[m[1]] = _num(m[2]), _num(m[3]), _num(m[4])
    table = body.split("## Sources", 1)[1].split("\n\n", 2)[1]
    sources = {m[1]: _num(m[2]) for m in re.finditer(r"^\| ([\w+]+) \| ([\d,]+) \|$", table, re.M)}
    report = {"seed": seed, "total": _num(re.search(r"\*\*([\d,]+) examples\.\*\*", body).group(1)),
              "counts": counts, "candidates": candidates, "rejected": rejected, "sources": sources,
              "rejection_rate": sum(rejected.values()) / sum(candidates.values())}
    return report, command


def test_the_committed_card_is_what_its_writer_writes():
    text = CARD.read_text()
    meta, body = split_card(text)
    assert DATASET_KEYS <= set(meta)
    assert meta["license"] == "mit" and meta["language"] == ["en"] and meta["size_categories"] == ["10K<n<100K"]
    assert meta["source_datasets"] == ["extended|alfred", "original"]
    report, command = report_from_card(body)
    assert report["total"] == 77_050 and sum(report["counts"].values()) == report["total"]
    assert render(report, command) == text  # a rebuild with the same figures writes this very card


def test_data_build_writes_the_front_matter(tmp_path):
    out, card = tmp_path / "build", tmp_path / "README.md"
    card.write_text("---\nlicense: mit\n---\n\n# an older card\n")
    r = CliRunner().invoke(data.app, ["build", "--alfred", str(ROOT / "data/alfred/alfred_train.jsonl.zst"),
                                      "--out", str(out), "--card", str(card), "--scale", "0.0005",
                                      "--limit-alfred", "4"])
    assert r.exit_code == 0, r.output
    meta, body = split_card(card.read_text())
    report = json.loads((out / "report.json").read_text())
    assert DATASET_KEYS <= set(meta) and meta["size_categories"] == [size_category(report["total"])] == ["n<1K"]
    assert set(meta["source_datasets"]) == {"extended|alfred", "original"}
    assert body.lstrip().startswith("# Planning dataset (RoboPlanner)") and "an older card" not in body


def test_size_categories():
    assert [size_category(n) for n in (0, 999, 1_000, 77_050, 100_000, 5_000_000, 10**8)] == [
        "n<1K", "n<1K", "1K<n<10K", "10K<n<100K", "100K<n<1M", "1M<n<10M", "10M<n<100M"]


def test_model_card_states_the_shipped_weights_figures():
    meta, body = split_card((WEIGHTS / "MODEL_CARD.md").read_text())
    assert meta["license"] == "mit" and meta["language"] == ["en"]
    shipped = json.loads((WEIGHTS / "planner.json").read_text())
    flat = " ".join(body.split())
    assert shipped["dataset_sha256"] in flat
    assert f"{shipped['examples']:,}" in flat and f"{shipped['steps']:,} steps" in flat
    assert f"{shipped['train_seconds_this_run']:,} s" in flat
    train, net = shipped["train"], shipped["net"]
    assert f"seed {train['seed']}, {train['epochs']} epochs, batch size {train['batch_size']}" in flat
    assert f"{net['n_layers']} layers, {net['n_heads']} heads, d_model {net['d_model']}" in flat
    for slot, accuracy in shipped["holdout_accuracy"].items():
        assert f"{100 * accuracy:.1f} %".replace("100.0 %", "100 %") in flat, slot
    assert f"{(WEIGHTS / 'planner.safetensors').stat().st_size:,} bytes" in flat
    fusion = json.loads((WEIGHTS / "readers.json").read_text())["fusion"]
    assert {f["alpha"] for f in fusion.values()} == {0.7} and "alpha 0.7" in flat
