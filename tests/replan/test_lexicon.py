"""The type lexicon: complete over the ontology, and the text normalisation it relies on."""

from __future__ import annotations

from importlib import resources

import pytest
import yaml

from robogpt_shared.ontology import load_ontology
from robogpt_replan.lexicon import load_colloquial, load_lexicon, normalize_text, split_name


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
    assert {"Desk", "DiningTable", "CoffeeTable", "SideTable", "CounterTop"} <= by_kind["flat surface"]
    assert by_kind["drinking cup"] == {"Cup", "Mug"}
    assert by_kind["spoon"] == {"Spoon", "Ladle"} and by_kind["fork"] == {"Fork"} and by_kind["turner"] == {"Spatula"}
    assert by_kind["knife"] == {"Knife", "ButterKnife"}  # a utensil stands in for one of the same use
    assert by_kind["cookware"] == {"Pot", "Pan", "Kettle"} and by_kind["seat"] >= {"ArmChair", "Sofa", "Chair"}
    # is_a only answers free text: "cutlery" finds a Spoon, the type Fork does not
    assert "cutlery" in lex["Spoon"].text_views and "cutlery" not in lex["Spoon"].type_views


def test_wordnet_names_join_the_aliases_and_a_shared_or_owned_name_stays_out():
    lex = load_lexicon()
    assert "icebox" in lex["Fridge"].text_views and "ballpoint pen" in lex["Pen"].names and "lav" in lex["Toilet"].names
    assert "coffee table book" not in lex["Book"].names  # it holds another type's name
    assert "toast" not in lex["Bread"].names  # a bare hyponym: not named with the type's head word
    assert "frying pan" in lex["Pan"].names and "cookware" in lex["Pot"].is_a
    assert "kettle" not in lex["Pot"].names  # WordNet's pot hyponym; Kettle owns the name
    assert "chest" not in lex["Box"].names  # WordNet's box hyponym, not named with "box"


def test_a_second_wordnet_sense_adds_names_and_a_category_of_another_type_stays_out():
    toilet = load_lexicon()["Toilet"]
    assert {"commode", "potty", "john", "lav"} <= set(toilet.names)  # the fixture's names and the room's
    assert "plumbing fixture" in toilet.is_a
    assert "stool" not in toilet.names  # Footstool is a stool in types.yaml
    assert "pot" not in toilet.names  # the Pot owns it


def _wordnet_words() -> set[str]:
    """Every lemma in wordnet.yaml, in any field of any type, normalised, also with its spaces dropped."""
    raw = yaml.safe_load(resources.files("robogpt_replan").joinpath("data", "wordnet.yaml").read_text())
    words: set[str] = set()
    for entry in raw.values():
        for field in ("synonyms", "hypernyms", "broader"):
            words.update(entry.get(field, []))
        words.update(x for kind in entry.get("hyponyms", []) for x in kind)
    normal = {normalize_text(w) for w in words}
    return normal | {w.replace(" ", "") for w in normal}


def test_every_colloquial_name_is_absent_from_wordnet_and_joins_its_type():
    colloquial, lex = load_colloquial(), load_lexicon()
    assert colloquial, "colloquial.yaml is empty"
    wordnet = _wordnet_words()
    for name, words in colloquial.items():
        for word, note in words.items():
            assert word not in wordnet and word.replace(" ", "") not in wordnet, f"{word} ({name}) is in WordNet's data"
            assert note, word
            assert word in lex[name].names
            assert all(word not in e.names for other, e in lex.items() if other != name)
