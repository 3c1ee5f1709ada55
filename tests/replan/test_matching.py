"""The embedding strategy on the dev set, on cases written here (not in the dev set), and alone."""

from __future__ import annotations

import asyncio

import pytest

from robogpt_shared.contracts.replan import Candidate, ReplanRequest
from robogpt_replan.evaluate import ReplanCase, load_cases, predict, raw_name_ranker, score, sweep
from tests.replan.conftest import DATA


def run(service, target, inventory, **kw):
    req = ReplanRequest(target=target, candidates=[Candidate(object_type=t) for t in inventory], **kw)
    return asyncio.run(service.replan(req))


def test_dev_set_meets_the_targets(service):
    cases = load_cases(DATA / "replan_dev.jsonl")
    s = score(cases, [p for p, _ in asyncio.run(predict(service, cases))])
    assert s.n == 40
    assert s.accuracy >= 0.90 and s.precision is not None and s.precision >= 0.95
    assert s.abstain_recall == 1.0


@pytest.mark.parametrize("name", ["replan_heldout.jsonl", "replan_test.jsonl"])
def test_heldout_cases_keep_precision(service, name):
    """Cases written for this service, none from the dev set (data/replan/README.md)."""
    cases = load_cases(DATA / name)
    dev_targets = {c.target.lower() for c in load_cases(DATA / "replan_dev.jsonl")}
    assert not any(c.target.lower() in dev_targets and c.expected is None for c in cases)
    s = score(cases, [p for p, _ in asyncio.run(predict(service, cases))])
    assert s.precision is not None and s.precision >= 0.95
    assert s.accuracy >= 0.65


def test_raw_names_do_not_reach_the_papers_threshold(service):
    """Why the lexicon exists: on bare CamelCase names Table-Desk is ~0.51, far below 0.7."""
    vecs = service.matcher.embedder.encode(["Table", "Desk"])
    assert 0.45 < float(vecs[0] @ vecs[1]) < 0.56
    cases = load_cases(DATA / "replan_dev.jsonl")
    (_, raw), = sweep(service, cases, [0.7], raw_name_ranker(service.matcher.embedder, split=False))
    (_, ours), = sweep(service, cases, [0.7])
    assert raw.accuracy < 0.6 and ours.accuracy > 0.9


@pytest.mark.parametrize(
    ("target", "inventory", "expected"),
    [
        # written here, not in the dev set
        ("Knife", ["ButterKnife", "Fork", "Spoon"], "ButterKnife"),
        ("Mug", ["Cup", "Bowl", "Plate"], "Cup"),
        ("FloorLamp", ["DeskLamp", "LightSwitch", "Sofa"], "DeskLamp"),
        ("kitchen sink", ["SinkBasin", "Faucet", "CounterTop"], "SinkBasin"),
        ("tomatoes", ["Tomato", "Potato", "Apple"], "Tomato"),
        ("the refrigerator", ["Fridge", "Microwave"], "Fridge"),
        ("SaltShaker", ["PepperShaker", "Pot", "Bowl"], None),
        ("Pencil", ["Pen", "Book", "Laptop"], None),
        ("Plate", ["Bowl", "Cup", "Pan"], None),
        ("wallet", ["CreditCard", "KeyChain", "CellPhone"], None),
        ("bicycle", ["BasketBall", "TennisRacket", "Chair"], None),
    ],
)
def test_written_cases(service, target, inventory, expected):
    assert run(service, target, inventory).replacement == expected


def test_exact_type_present_wins_with_similarity_one(service):
    r = run(service, "cell phone", ["Laptop", "CellPhone", "KeyChain"])
    assert (r.replacement, r.similarity, r.target_type) == ("CellPhone", 1.0, "CellPhone")


def test_ranked_is_sorted_distinct_and_complete(service):
    r = run(service, "couch", ["ArmChair", "sofa", "Sofa", "CoffeeTable", "Pillow"])
    names = [c.object_type for c in r.ranked]
    assert names[0] == "Sofa" and sorted(names) == ["ArmChair", "CoffeeTable", "Pillow", "Sofa"]
    sims = [c.similarity for c in r.ranked]
    assert sims == sorted(sims, reverse=True) and r.similarity == sims[0]


def test_threshold_decides_and_similarity_is_reported_when_abstaining(service):
    inv = ["Chair", "Pillow", "Dresser"]
    low = run(service, "ArmChair", inv, threshold=0.5)
    high = run(service, "ArmChair", inv, threshold=0.99)
    assert low.replacement == "Chair" and high.replacement is None
    assert low.similarity == high.similarity < 0.99 and high.threshold == 0.99


def test_pixels_break_ties_between_equal_scores(service):
    req = lambda px: ReplanRequest(
        target="table", candidates=[Candidate(object_type="SideTable", pixels=px[0]),
                                    Candidate(object_type="CoffeeTable", pixels=px[1])])
    a = asyncio.run(service.replan(req((10, 5000))))
    b = asyncio.run(service.replan(req((5000, 10))))
    assert a.ranked[0].similarity == a.ranked[1].similarity == 1.0
    assert {a.replacement, b.replacement} == {"SideTable", "CoffeeTable"}


def test_no_candidates_abstains(service):
    r = run(service, "Fridge", [])
    assert (r.replacement, r.similarity, r.ranked) == (None, 0.0, [])


def test_case_scoring():
    cases = [ReplanCase(target="a", inventory=["X"], expected="X", acceptable=["Y"]),
             ReplanCase(target="b", inventory=["X"], expected=None),
             ReplanCase(target="c", inventory=["X"], expected="X")]
    s = score(cases, ["Y", "X", None])
    assert (s.accuracy, s.precision, s.abstain_recall, s.substitutions) == (0.3333, 0.5, 0.0, 2)
    assert score(cases[2:], [None]).precision is None


def test_no_type_stands_in_for_another_kind(service):
    """Ontology-wide audit: with every other type present, a type target is only ever replaced by a
    type of its own kind, or by one listed here (all below 0.9) as a deliberate near-kind."""
    lex = service.matcher.lexicon
    near_kinds = {("HandTowel", "Towel"), ("Towel", "HandTowel")}
    for target in lex:
        r = run(service, target, [n for n in lex if n != target])
        if r.replacement is not None and lex[r.replacement].kind != lex[target].kind:
            assert (target, r.replacement) in near_kinds and r.similarity < 0.9, (target, r.replacement)


def test_free_text_reaches_broader_categories(service):
    assert run(service, "cutlery", ["Spoon", "Plate", "Bowl"]).replacement == "Spoon"
    assert run(service, "curtain", ["ShowerCurtain", "Towel"]).replacement == "ShowerCurtain"
    assert run(service, "Curtains", ["ShowerCurtain", "Towel"]).replacement is None  # the window kind
