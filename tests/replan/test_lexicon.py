"""The type lexicon: complete over the ontology, and the text normalisation it relies on."""

from __future__ import annotations

import pytest

from robogpt_shared.ontology import load_ontology
from robogpt_replan.lexicon import load_lexicon, normalize_text, split_name


@pytest.mark.parametrize(
    ("name", "words"),
    [("CoffeeTable", "coffee table"), ("TVStand", "tv stand"), ("CD", "cd"), ("SinkBasin", "sink basin"),
     ("Glassbottle", "glassbottle"), ("AppleSliced", "apple sliced"), ("trash_can", "trash can")],
)
def test_split_name(name, words):
    assert split_name(name) == words


def test_normalize_text_drops_articles_and_case():
    assert normalize_text("  The TV remote ") == "tv remote"
    assert normalize_text("an Apple") == "apple"
    assert normalize_text("anchor") == "anchor"  # only whole leading articles


def test_every_ontology_type_is_described():
    lex = load_lexicon()
    assert set(lex) == set(load_ontology().objects) and len(lex) == 118
    for entry in lex.values():
        assert entry.names[0] == split_name(entry.name)
        assert entry.kind and entry.gloss
        assert set(entry.type_views) == {*entry.names, entry.kind}
        assert set(entry.text_views) == {*entry.type_views, *entry.is_a}


def test_kinds_group_stand_ins_and_isolate_the_rest():
    lex = load_lexicon()
    by_kind: dict[str, set[str]] = {}
    for e in lex.values():
        by_kind.setdefault(e.kind, set()).add(e.name)
    assert {"Desk", "DiningTable", "CoffeeTable", "SideTable"} <= by_kind["table"]
    assert by_kind["drinking cup"] == {"Cup", "Mug"}
    assert by_kind["fork"] == {"Fork"} and by_kind["spoon"] == {"Spoon"}
    # is_a only answers free text: "cutlery" finds a Spoon, the type Fork does not
    assert "cutlery" in lex["Spoon"].text_views and "cutlery" not in lex["Spoon"].type_views
