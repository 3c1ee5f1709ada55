"""The embedding strategy on the dev set, on cases written here (not in the dev set), and alone."""

from __future__ import annotations

import asyncio

import pytest

from robogpt_shared.contracts.replan import Candidate, ReplanRequest
from robogpt_replan.evaluate import ReplanCase, cross_validate, load_cases, predict, raw_name_ranker, score, sweep
from tests.replan.conftest import DATA


def run(service, target, inventory, **kw):
    req = ReplanRequest(target=target, candidates=[Candidate(object_type=t) for t in inventory], **kw)
    return asyncio.run(service.replan(req))


def test_the_234_case_dev_set_cross_validated(service):
    """The held-out folds, not the fit (docs/replan.md): 96.2 % accuracy, 98.8 % precision. The
    default threshold is the one picked on all 234 (settings.py)."""
    result = cross_validate(service, load_cases(DATA / "replan_cases_dev.jsonl"), folds=5)
    held = result["held_out"]
    assert held["n"] == 234 and held["accuracy"] >= 0.955 and held["precision"] >= 0.98
    assert 0.7 <= min(result["fold_thresholds"]) and service.threshold == result["threshold"]
    assert [f["n"] for f in result["folds"]] == [47, 47, 47, 47, 46] and min(f["accuracy"] for f in result["folds"]) >= 0.89


def test_the_probes_keep_what_they_score(service):
    """The two probes, dev files after their first runs: replan_cases_probe.jsonl keeps its
    substitutions at or above 97 % right; replan_probe2.jsonl (replan_dev's style, half abstentions)
    scored 76.2 % / 75.0 % on its first run and 83.3 % / 81.0 % after the rules its misses led to."""
    cases = load_cases(DATA / "replan_cases_probe.jsonl")
    s = score(cases, [p for p, _ in asyncio.run(predict(service, cases))])
    assert s.n == 61 and s.precision >= 0.97 and s.accuracy >= 0.84
    cases = load_cases(DATA / "replan_probe2.jsonl")
    s = score(cases, [p for p, _ in asyncio.run(predict(service, cases))])
    assert s.n == 42 and s.accuracy >= 0.83 and s.precision >= 0.8


def test_the_test_cases_scored_as_they_were_once(service):
    """replan_cases_test.jsonl was used for no decision; these floors are under what it scored
    once with the final configuration (87.5 % accuracy, 95.2 % precision; 90.0 % and 95.5 % after the
    probe's changes; 88.75 % and 95.3 % after replan_dev's reading of utensils, whose Spatula is no Ladle):
    a change that loses ground on it fails here."""
    cases = load_cases(DATA / "replan_cases_test.jsonl")
    s = score(cases, [p for p, _ in asyncio.run(predict(service, cases))])
    assert s.n == 80 and s.accuracy >= 0.88 and s.precision >= 0.95


def test_raw_names_do_not_reach_the_papers_threshold(service):
    """Why the lexicon exists: on bare CamelCase names Table-Desk is ~0.51, far below 0.7."""
    vecs = service.matcher.embedder.encode(["Table", "Desk"])
    assert 0.45 < float(vecs[0] @ vecs[1]) < 0.56
    cases = load_cases(DATA / "replan_cases_dev.jsonl")
    (_, raw), = sweep(service, cases, [0.8], raw_name_ranker(service.matcher.embedder, split=False))
    (_, ours), = sweep(service, cases, [0.8])
    assert raw.accuracy < 0.75 and ours.accuracy > 0.9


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
        ("SaltShaker", ["PepperShaker", "Pot", "Bowl"], None),  # another condiment: a wrong object
        ("Watch", ["AlarmClock", "Box", "Dresser"], None),  # worn, not a bedside clock
        ("mixer tap", ["Faucet", "SinkBasin", "Mug"], "Faucet"),  # a compound names a kind of its head
        ("kitchen tap's", ["Faucet", "SinkBasin", "Mug"], "Faucet"),  # ... a possessive head too
        ("toilet bowl", ["Bowl", "Toilet", "Cup"], "Toilet"),  # ... unless another word names a type
        ("Pencil", ["Pen", "Book", "Laptop"], "Pen"),
        ("Plate", ["Bowl", "Cup", "Pan"], "Bowl"),
        ("Fridge", ["Pot", "Cabinet", "Microwave"], None),
        ("toliet", ["Toilet", "SinkBasin"], "Toilet"),  # a misspelling, by its letters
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
    inv = ["Bed", "Pillow", "Dresser"]
    low = run(service, "beanbag", inv, threshold=0.3)
    high = run(service, "beanbag", inv, threshold=0.99)
    assert low.replacement is not None and high.replacement is None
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
    """Ontology-wide audit: with every other type present and the role the type plays when a plan
    uses it for what it is (its own pickupable / openable / toggleable flags; as a receptacle, one
    thing it takes), a type target is only ever replaced by a type of its own kind, its sliced form,
    or one listed here (below 0.9) as a deliberate near-kind."""
    from robogpt_shared.contracts.replan import Needs
    from robogpt_shared.ontology import load_ontology

    onto = load_ontology()
    lex = service.matcher.lexicon
    # the parts and forms of one thing (a sink and its basin, a knob and its burner, a lid and its
    # hamper), a tv cabinet for a cabinet, decor for decor: each at most at the similarity measured when this was written
    near_kinds = {("Bathtub", "BathtubBasin"): 0.84, ("Sink", "SinkBasin"): 1.0, ("StoveKnob", "StoveBurner"): 0.77,
                  ("LaundryHamperLid", "LaundryHamper"): 0.8, ("Cabinet", "TVStand"): 0.76}
    for target in lex:
        info = onto.objects[target]
        takes = sorted(onto.receptacle_accepts.get(target, ()))[:1] if info.receptacle else []
        needs = Needs(affordances=[a for a in ("pickupable", "openable", "toggleable") if getattr(info, a)],
                      holds=takes)
        r = run(service, target, [n for n in lex if n != target], needs=needs)
        whole = target.removesuffix("Sliced")
        if r.replacement is not None and lex[r.replacement].kind != lex[target].kind \
                and r.replacement not in (f"{target}Sliced", whole):
            pair = (target, r.replacement)
            assert pair in near_kinds and r.similarity <= near_kinds[pair], (pair, r.similarity)


def test_free_text_reaches_broader_categories(service):
    assert run(service, "cutlery", ["Spoon", "Plate", "Bowl"]).replacement == "Spoon"
    assert run(service, "curtain", ["ShowerCurtain", "Towel"]).replacement == "ShowerCurtain"
    assert run(service, "Curtains", ["ShowerCurtain", "Towel"]).replacement is None  # the window kind


def test_two_compounds_count_as_much_as_their_heads_agree(service):
    """A shared modifier is no shared kind: "wine glass" is 0.83 from "wine bottle" as phrases, but
    a glass is no bottle; the type Painting met the Statue only through "nude painting" / "nude
    sculpture" (0.82). Compounds with one head still meet ("coffee mug" and "mug")."""
    from robogpt_replan.lexicon import head_word

    assert [head_word(p) for p in ("wine glass", "bar of soap", "inside of the bathtub", "plumber's helper", "cup")] \
        == ["glass", "soap", "bathtub", "helper", "cup"]
    glass = run(service, "wine glass", ["WineBottle", "Vase", "Bowl"])
    assert glass.replacement is None and glass.similarity < 0.7
    assert run(service, "Painting", ["Statue", "Poster", "Mirror"]).replacement is None
    assert run(service, "coffee mug", ["Mug", "Bowl"]).replacement == "Mug"


def test_a_type_is_replaced_only_by_what_offers_its_own_interactions(service):
    """A Pot holds things and a Kettle holds nothing: the Kettle is no Pot, though both are cookware
    and the plan asks only to pick it up. An ArmChair offers all a Chair does, so it stands in."""
    from robogpt_shared.contracts.replan import Needs
    from robogpt_replan.roles import failures

    assert failures("Kettle", Needs(), "Pot") == ["receptacle, as Pot is"]
    assert failures("Pot", Needs(), "Kettle") == [] and failures("ArmChair", Needs(), "Chair") == []
    assert failures("Kettle", Needs()) == []  # free text has no type of its own to compare with
    r = run(service, "Pot", ["Kettle", "Pan", "StoveBurner"], needs=Needs(affordances=["pickupable"]))
    assert r.replacement == "Pan"
    assert next(c.fails for c in r.ranked if c.object_type == "Kettle") == ["receptacle, as Pot is"]
    assert run(service, "Pot", ["Kettle"]).replacement is None
    assert run(service, "Chair", ["ArmChair", "Desk"]).replacement == "ArmChair"


def test_a_kind_named_as_a_closed_compound_is_an_alias(service):
    """WordNet's hyponyms named by the type's head word join its names, one word or two: "teacup"
    (a cup), "stockpot" (a pot); one not so named ("toast" for bread) stays out."""
    lex = service.matcher.lexicon
    assert "teacup" in lex["Cup"].aliases and "stockpot" in lex["Pot"].aliases
    assert "toast" not in lex["Bread"].aliases
    assert run(service, "teacup", ["Kettle", "Cup", "Mug"]).replacement == "Cup"
