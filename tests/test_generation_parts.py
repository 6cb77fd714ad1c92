"""The bigram LM, the judge and the Incremental Algorithm, on hand-made cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lsp_torch.data.gold import GoldLexicon
from lsp_torch.evaluation.judge import aggregate, dice, judge, miss, split_description
from lsp_torch.generation.incremental import describe_annotated, incremental_algorithm, relational_incremental
from lsp_torch.generation.language_model import END, START, UNK, BigramLM
from lsp_torch.generation.vocabulary import build_vocabulary
from lsp_torch.semantics.lexicon import induce_lexicon
from lsp_torch.semantics.tokens import tokenize_many


@pytest.fixture(scope="module")
def lm() -> BigramLM:
    return BigramLM([["the", "red", "ball"], ["red", "ball"], ["the", "ball", "on", "the", "cube"]])


def test_lm_conditionals_sum_to_one(lm: BigramLM) -> None:
    for prev in [START, "the", "red", "ball", "cube", "never-seen"]:
        total = sum(lm.prob(prev, w) for w in lm.outcomes())
        assert total == pytest.approx(1.0, abs=1e-12), prev


def test_lm_keeps_mass_for_unseen_bigrams_and_prefers_seen_ones(lm: BigramLM) -> None:
    assert lm.prob("cube", "red") > 0.0  # never seen after "cube"
    assert lm.prob("the", "red") > lm.prob("the", "on")
    assert lm.logprob(["the", "red", "ball"]) > lm.logprob(["ball", "red", "the"])
    assert lm.prob("red", "zebra") == pytest.approx(lm.prob("red", UNK))
    expected = math.log(lm.prob(START, "red")) + math.log(lm.prob("red", "ball")) + math.log(lm.prob("ball", END))
    assert lm.logprob(["red", "ball"]) == pytest.approx(expected)


def test_lm_rejects_bad_interpolation() -> None:
    with pytest.raises(ValueError):
        BigramLM([["a"]], interpolation=1.0)


def test_incremental_algorithm_textbook_example() -> None:
    """Dale and Reiter (1995): a small black dog, a large white dog, a small black cat; preference type,
    colour, size. The algorithm says "the black dog": type rules out the cat, colour the white dog."""
    objects = [{"type": "dog", "colour": "black", "size": "small"},
               {"type": "dog", "colour": "white", "size": "large"},
               {"type": "cat", "colour": "black", "size": "small"}]  # fmt: skip
    chosen, left = incremental_algorithm(objects, 0, ("type", "colour", "size"))
    assert chosen == {"type": "dog", "colour": "black"} and not left
    chosen, left = incremental_algorithm(objects, 2, ("type", "colour", "size"))
    assert chosen == {"type": "cat"} and not left
    # no attribute separates two identical objects: the head noun alone, a distractor left
    chosen, left = incremental_algorithm([objects[0], dict(objects[0])], 0, ("type", "colour", "size"))
    assert chosen == {"type": "dog"} and left == {1}


def test_relational_incremental_uses_a_landmark_when_attributes_fail() -> None:
    objects = [{"type": "ball", "color": "red", "size": "small"}, {"type": "ball", "color": "red", "size": "small"},
               {"type": "cube", "color": "blue", "size": "large"}]  # fmt: skip
    on = np.zeros((3, 3), dtype=bool)
    on[0, 2] = True
    d = relational_incremental(objects, {"on-top-of": on}, 0, always_relate=False)
    assert d.relation == "on-top-of" and d.landmark == 2
    assert d.text == "the ball on top of the cube"


@pytest.fixture(scope="module")
def gold(gold_lexicon_path) -> GoldLexicon:  # type: ignore[no-untyped-def]
    return GoldLexicon.load(gold_lexicon_path)


def test_split_description(gold: GoldLexicon) -> None:
    assert split_description("the red ball on top of the blue cube", gold) == (
        ["the", "red", "ball"], "on-top-of", ["the", "blue", "cube"])
    assert split_description("the ball on the left", gold) == (["the", "ball", "on", "the", "left"], None, [])
    assert split_description("ball infront of the cube", gold)[1] == "in-front-of"


def test_judge_on_right_and_wrong_descriptions(gre3d3, gold: GoldLexicon) -> None:
    scene = gre3d3.scenes["1"]  # o1 small green ball on top of o2 large blue cube; o0 another large blue cube
    right = judge("the small green ball on top of the blue cube", scene, "o1", gold)
    assert (right.adjectives, right.adjectives_correct, right.nouns, right.nouns_correct) == (3, 3, 2, 2)
    assert right.relation_correct and right.unique and right.nouns_relation_correct and right.landmark == "o2"
    assert right.attributes == {"tg_size", "tg_col", "tg_type", "rel", "lm_col", "lm_type"}
    wrong_rel = judge("the green ball in front of the blue cube", scene, "o1", gold)
    assert wrong_rel.relational and not wrong_rel.relation_correct and not wrong_rel.unique
    wrong_words = judge("the red cube on top of the ball", scene, "o1", gold)
    assert wrong_words.adjectives_correct == 0 and wrong_words.nouns_correct == 0
    assert not wrong_words.nouns_relation_correct
    not_unique = judge("the cube", scene, "o2", gold)
    assert not not_unique.unique and not not_unique.relational and not_unique.nouns_correct == 1
    no_noun = judge("the one on top of the cube", scene, "o1", gold)
    assert no_noun.nouns == 2 and no_noun.nouns_correct == 1 and no_noun.relation_correct
    row = aggregate([(right, 1.0, 1.0), (wrong_rel, 1.0, 0.0)])
    assert row["relations"] == 0.5 and row["unique"] == 0.5 and row["dice"] == 0.5
    assert row["adjectives"] == pytest.approx(5 / 5)
    # the relation counts only with a landmark its words are true of: o1 rests on a blue cube
    wrong_landmark = judge("the small green ball on top of the red cube", scene, "o1", gold)
    assert wrong_landmark.relational and not wrong_landmark.relation_correct and not wrong_landmark.unique
    assert judge("the green ball on top of the ball", scene, "o1", gold).relation_correct is False
    # no description, or no segment to describe: wrong on every count
    row = aggregate([(right, 1.0, 1.0), (miss(), 1.0, 0.0)])
    assert (row["adjectives"], row["nouns"], row["relations"], row["unique"]) == (0.75, 2 / 3, 0.5, 0.5)


def test_dice() -> None:
    assert dice({"a", "b"}, {"b", "c"}) == 0.5
    assert dice(set(), set()) == 1.0
    assert dice({"a"}, set()) == 0.0


def test_incremental_on_the_annotation_is_judged_right(gre3d3, gold: GoldLexicon) -> None:
    for sid, scene in gre3d3.scenes.items():
        d = describe_annotated(scene, scene.target)
        j = judge(d.text, scene, scene.target, gold)
        assert j.relational and j.relation_correct and j.nouns_correct == j.nouns, (sid, d.text)


def test_vocabulary_takes_nouns_from_referents_and_colours_the_tagger_calls_propn() -> None:
    texts = ["small red ball", "red ball", "the red ball on the left hand side", "the ball on the left hand side",
             "small red ball on top of the blue cube", "the blue cube", "blue cube in front of the red cube",
             "ball ontop of the cube", "the cube on the left hand side"]  # fmt: skip
    toks = tokenize_many(texts)
    assert [t.pos for t in toks[1]] == ["PROPN", "PROPN"]  # the tagger's reading of a bare fragment
    vocab = build_vocabulary(toks, induce_lexicon(texts, "lsp_det"), min_count=2, min_relation_count=1)
    assert set(vocab.nouns) == {"ball", "cube"}  # not "hand", "side" (no object) nor "ontop" (a part: "of")
    assert {"small", "red", "blue"} <= set(vocab.adjectives)
    assert (("in", "front", "of"), 1) in vocab.relation_phrases


def test_vocabulary_keeps_a_noun_the_tagger_mostly_calls_aux() -> None:
    """In fragments the tagger says AUX for "can" (and NOUN for the colour before it); "can" is a noun, generated
    with its NOUN reading, and the colours stay adjectives."""
    texts = ["the blue can", "the can", "a can", "there is a can on the table", "the yellow can behind the box",
             "the can to the left of the box", "pick up the red can", "the blue box", "the yellow box",
             "the red box", "a blue box", "the yellow box behind the can",
             "there is a can next to the box"]  # fmt: skip
    toks = tokenize_many(texts)
    assert [t.pos for t in toks[0]] == ["DET", "NOUN", "AUX"]
    vocab = build_vocabulary(toks, induce_lexicon(texts, "lsp_det"), min_count=2, min_relation_count=1)
    assert {"can", "box"} <= set(vocab.nouns) and not {"blue", "yellow", "red"} & set(vocab.nouns)
    assert vocab.token("can").pos == "NOUN"
    assert {"blue", "yellow"} <= set(vocab.adjectives)
