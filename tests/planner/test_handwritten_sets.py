"""The hand-written planner sets (data/planner/handwritten_dev.jsonl, handwritten_test.jsonl): frozen,
valid, and phrased in a way the training generator does not produce.

Overlap measure (data/planner/README.md): an instruction is lower-cased and split into words
(letters, digits, apostrophes); every surface form of an ontology type (robogpt_planner.type_names,
with its plural) becomes the slot `X`, and counts (two ... five, 2 ... 5, both) become `N`. Its
*template share* is the fraction of its slotted word 5-grams (the whole slotted text when shorter)
that occur in a sample of the generator's output slotted the same way, every template family
(`templates.GENERATORS`) with its noisy rewrites, drawn by `build.templated_examples`. No
instruction may have a share above 1/2 ("mostly the generator's phrasing"), and none may equal a
generated instruction once slotted.
"""

from __future__ import annotations

import hashlib
import json
import random
import re
import statistics
from collections import Counter
from functools import cache
from pathlib import Path

import pytest
from robogpt_planner.plan_validator import validate
from robogpt_planner.training.dataset import build, templates
from robogpt_planner.training.dataset.goal_wording import plural
from robogpt_planner.type_names import names
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import read_jsonl

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "data/planner"
NEW = ("quantity", "hidden", "prefix", "compound", "long")  # the categories beyond ALFRED
SEVEN = ("pick_and_place_simple", "pick_two_obj_and_place", "look_at_obj_in_light",
         "pick_clean_then_place_in_recep", "pick_heat_then_place_in_recep", "pick_cool_then_place_in_recep",
         "pick_and_place_with_movable_recep")
# frozen 2026-12-18 (data/planner/README.md): sha256 of the file and records per category
FROZEN = {
    "handwritten_dev.jsonl": (
        "dd07a679a109c35983a8c12d8302d6256e6afcb4b859e057962bb27489a462f9",
        dict.fromkeys(NEW, 20) | dict.fromkeys(SEVEN, 15),
    ),
    "handwritten_test.jsonl": (
        "f3ebef069ecf6952ac94792f1e8a193023c5f39438ab8ffd412b3c77321e676b",
        dict.fromkeys(NEW, 10) | dict.fromkeys(SEVEN, 8),
    ),
    # two probes of the hidden block, written after the first two sets (data/planner/README.md)
    "handwritten_probe.jsonl": (
        "ab5e7d0afac8b8836d142d9eb4e1dcce459217931ef5793fd90e148f226625a6",
        {"hidden": 30, "open_source": 4, "long": 10},
    ),
    "handwritten_probe2.jsonl": (
        "61f18e5696f86c2199b751670c009fee5fd2bc071493603167d3d649e776d4c9",
        {"hidden": 15, "open_source": 3},
    ),
    "handwritten_probe3.jsonl": (  # quantity, environment statements, compounds, lists
        "ce951c2812e3cde986c2156c3e1f1daa7913c850c759f81a4ecbfe24562d19c6",
        dict.fromkeys(("quantity", "prefix", "compound", "long"), 10),
    ),
    "handwritten_probe4.jsonl": (  # every block, written after probe3's fixes (2026-12-18, evening)
        "a2e2d2d9c9948a69bb0a4033d908942ae220d0c4ae9a2499ab524b3e47f48a88",
        dict.fromkeys(("hidden", "compound", "long", "prefix"), 6) | dict.fromkeys(("quantity", "alfred"), 3),
    ),
}
GENERATOR_PHRASED = {  # probe records the generator phrases (data/planner/README.md)
    "hw-probe-hidden-01", "hw-probe-hidden-03", "hw-probe-hidden-10", "hw-probe-hidden-12",
    "hw-probe-hidden-15", "hw-probe-hidden-21", "hw-probe-hidden-22", "hw-probe-hidden-23",
    "hw-probe-hidden-24", "hw-probe-hidden-29", "hw-probe-long-02", "hw-probe-long-05",
    "hw-probe-long-06", "hw-probe-long-09", "hw-probe-open_source-01", "hw-probe-open_source-02",
    "hw-probe2-hidden-03", "hw-probe2-hidden-05", "hw-probe2-hidden-08", "hw-probe2-hidden-10",
    "hw-probe2-open_source-01", "hw-probe2-open_source-02",
    "hw-probe3-compound-01", "hw-probe3-compound-03", "hw-probe3-compound-04", "hw-probe3-compound-06",
    "hw-probe3-compound-07", "hw-probe3-compound-08", "hw-probe3-compound-09", "hw-probe3-compound-10",
    "hw-probe3-long-03", "hw-probe3-prefix-01", "hw-probe3-prefix-02", "hw-probe3-prefix-03",
    "hw-probe3-prefix-05", "hw-probe3-prefix-06", "hw-probe3-prefix-07", "hw-probe3-prefix-08",
    "hw-probe3-prefix-09", "hw-probe3-quantity-01", "hw-probe3-quantity-06", "hw-probe3-quantity-08",
    "hw-probe4-alfred-01", "hw-probe4-alfred-02", "hw-probe4-compound-01", "hw-probe4-compound-02",
    "hw-probe4-compound-03", "hw-probe4-compound-05", "hw-probe4-compound-06", "hw-probe4-hidden-02",
    "hw-probe4-hidden-04", "hw-probe4-prefix-01", "hw-probe4-prefix-02", "hw-probe4-prefix-04",
    "hw-probe4-prefix-05", "hw-probe4-prefix-06", "hw-probe4-quantity-01", "hw-probe4-quantity-02",
}
PREFIXED = {"dev": 10, "test": 5, "probe3": 5}  # records with an environment prefix field, at least
FIELDS = {"id", "category", "instruction", "prefix", "plan", "notes"}
GRAM = 5
MAX_SHARE = 0.5
SAMPLE_PER_FAMILY = 1000  # the generator's families at ~0.8 ms an example: a few seconds in all
COUNTS = {"two", "three", "four", "five", "2", "3", "4", "5", "both"}


def load(name: str) -> list[dict]:
    lines = (DATA / name).read_text(encoding="utf-8").splitlines()
    return [json.loads(line) for line in lines if line.strip()]


SETS = {name: load(name) for name in FROZEN}
ALL = [r for records in SETS.values() for r in records]


def words(text: str) -> list[str]:
    return re.findall(r"[a-z0-9']+", text.lower())


@cache
def _forms() -> dict[str, list[tuple[str, ...]]]:
    """Each type's surface forms and their plurals as word tuples, by first word, longest first."""
    forms = {tuple(words(form)) for t in load_ontology().objects for n in names(t) for form in (n, plural(n))}
    by_first: dict[str, list[tuple[str, ...]]] = {}
    for f in sorted(forms, key=len, reverse=True):
        by_first.setdefault(f[0], []).append(f)
    return by_first


def slotted(text: str) -> tuple[str, ...]:
    toks, out, i = words(text), [], 0
    while i < len(toks):
        for form in _forms().get(toks[i], ()):
            if tuple(toks[i:i + len(form)]) == form:
                out.append("X")
                i += len(form)
                break
        else:
            out.append("N" if toks[i] in COUNTS else toks[i])
            i += 1
    return tuple(out)


def grams(toks: tuple[str, ...], n: int) -> set[tuple[str, ...]]:
    return {toks[i:i + n] for i in range(len(toks) - n + 1)}


@pytest.fixture(scope="module")
def generated() -> list[str]:
    rng = random.Random(0)
    counts = dict.fromkeys(templates.CATEGORIES, SAMPLE_PER_FAMILY)
    rows = [row for row, _ in build.templated_examples(counts, rng, [])]
    assert Counter(r["category"] for r in rows) == counts  # every template family is in the sample
    return [r["instruction"] for r in rows]


def test_files_are_frozen():
    readme = (DATA / "README.md").read_text(encoding="utf-8")
    for name, (sha, _) in FROZEN.items():
        digest = hashlib.sha256((DATA / name).read_bytes()).hexdigest()
        assert digest == sha, f"{name} changed: the set is frozen"
        assert sha in readme, f"data/planner/README.md does not record the sha256 of {name}"


@pytest.mark.parametrize("name", list(FROZEN))
def test_records_and_counts(name):
    records = SETS[name]
    split = name.removeprefix("handwritten_").removesuffix(".jsonl")
    for r in records:
        assert {"id", "category", "instruction", "plan"} <= set(r) <= FIELDS, r.get("id")
        assert r["id"].startswith(f"hw-{split}-") and r["instruction"].strip()
        assert r.get("prefix", "x").strip()
    assert len({r["id"] for r in records}) == len(records)
    assert Counter(r["category"] for r in records) == FROZEN[name][1]
    # environment statements come in the prefix field too, not only inside the instruction
    assert sum(1 for r in records if "prefix" in r) >= PREFIXED.get(split, 0)


def test_instructions_are_distinct_from_each_other_and_the_old_dev_set():
    old = {" ".join(words(r["instruction"])) for r in read_jsonl(DATA / "generalization_dev.jsonl")}
    mine = [" ".join(words(r["instruction"])) for r in ALL]
    assert len(set(mine)) == len(mine)
    assert not set(mine) & old


@pytest.mark.parametrize("record", ALL, ids=[r["id"] for r in ALL])
def test_every_plan_validates(record):
    plan = [PlanStep.model_validate(s) for s in record["plan"]]
    assert [s.model_dump(mode="json") for s in plan] == record["plan"]  # ontology spelling already
    assert validate(plan) is None, validate(plan)
    if record["category"] == "long" and not record["id"].startswith("hw-probe"):
        assert len(plan) >= 25  # the probes' "long" are lists of three goals


def test_no_template_family_produces_their_phrasing(generated):
    index = {n: set() for n in range(1, GRAM + 1)}
    whole = set()
    for text in generated:
        s = slotted(text)
        whole.add(s)
        for n in index:
            index[n] |= grams(s, n)
    shares, phrased = {}, set()
    for r in ALL:
        s = slotted(r["instruction"])
        n = min(GRAM, len(s))
        mine = grams(s, n)
        shares[r["id"]] = len(mine & index[n]) / len(mine)
        if s in whole or shares[r["id"]] > MAX_SHARE:
            phrased.add(r["id"])
    # the probes were not rewritten against the generator: the ones it phrases are known and listed
    assert phrased == GENERATOR_PHRASED, f"phrased as the generator writes: {sorted(phrased)}"
    main = [v for k, v in shares.items() if not k.startswith("hw-probe")]
    assert statistics.fmean(main) < 0.25


def test_none_are_training_data(generated):
    """No instruction (lower case, punctuation aside) is a training instruction: ALFRED train (the
    dataset's ALFRED and robust rows come from it), the templated sample, the committed held-out
    multigoal set, and the built dataset when it is there (data/planning/build/planning.jsonl)."""
    def norm(text: str) -> str:
        return " ".join(words(text))

    seen = {norm(r["instruction"]) for r in read_jsonl(ROOT / "data/alfred/alfred_train.jsonl.zst")}
    seen |= {norm(t) for t in generated}
    seen |= {norm(r["instruction"]) for r in read_jsonl(DATA / "heldout_multigoal.jsonl.zst")}
    built = ROOT / "data/planning/build/planning.jsonl"
    if built.exists():
        seen |= {norm(r["instruction"]) for r in read_jsonl(built)}
    clash = [r["id"] for r in ALL if norm(r["instruction"]) in seen]
    # the two probe records whose instruction is a plain ALFRED line: what they test is the prefix, a
    # statement that must change nothing ("The window is open and it's sunny.", "The kitchen has a
    # fridge and a dining table.")
    assert clash == ["hw-probe3-prefix-07", "hw-probe4-prefix-04"]
