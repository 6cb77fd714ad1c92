"""Words of any script: predicate names read back, corpora with non-ASCII words, and an online learner that a
failing example cannot poison."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import pytest

from lsp_torch.evaluation.oracle import oracle_check
from lsp_torch.interactive import learner as learner_module
from lsp_torch.semantics.lexicon import Lexicon, induce_lexicon
from lsp_torch.semantics.logic import E, Lam, Pred, Var
from lsp_torch.semantics.notation import from_string, predicate_name, to_string

WORDS = ["café", "grün", "naïve", "größer", "esfera-vermelha", "立方体", "λευκός", "गेंद", "exists", "_x", "ball"]


@pytest.mark.parametrize("word", WORDS)
def test_predicate_names_of_any_script_read_back(word: str) -> None:
    x = Var("x", E)
    name = predicate_name(word)
    term = Lam(x, Pred(name, 1)(x))
    assert from_string(to_string(term)) == term
    rel = Lam(x, Pred(name + "-rel", 2)(x, x))
    assert from_string(to_string(rel)) == rel


def test_predicate_names_are_distinct_and_ascii_words_keep_theirs() -> None:
    assert len({predicate_name(w) for w in [*WORDS, "_café", "__x", "_exists"]}) == len(WORDS) + 3
    assert predicate_name("ball") == "ball" and predicate_name("on-top") == "on-top"
    assert predicate_name("cafe\u0301") == predicate_name("café")  # one normal form (NFC)


def test_lexicon_of_non_ascii_words_round_trips() -> None:
    lex = induce_lexicon(["the café ball", "the grün cube on the größer box", "a naïve 立方体", "the λευκός ball"])
    assert {"café", "grün", "größer", "_λευκός"} <= lex.categories
    again = Lexicon.from_json(lex.to_json())
    assert again.to_json() == lex.to_json()


def test_oracle_reads_a_latin1_corpus_with_non_ascii_words(tmp_path: Path, gre3d3_root: Path,
                                                            gold_lexicon_path: Path) -> None:  # fmt: skip
    from lsp_torch.data import load_corpus
    from lsp_torch.data.gold import GoldLexicon

    text = (gre3d3_root / "descriptions.csv").read_bytes().decode("latin-1").replace("\r", "\n")
    rows = list(csv.reader(io.StringIO(text)))
    col = rows[0].index("desc")
    rows = rows[:40]
    rows[1][col], rows[2][col] = "the grün ball on the café cube", "the naïve größer ball"
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\r").writerows(rows)
    (tmp_path / "descriptions.csv").write_bytes(buf.getvalue().encode("latin-1"))
    (tmp_path / "scenes.json").write_bytes((gre3d3_root / "scenes.json").read_bytes())
    for d in ("stimuli", "stimuli_clean"):
        os.symlink(gre3d3_root / d, tmp_path / d)
    corpus = load_corpus(tmp_path)
    assert corpus.examples[0].text == "the grün ball on the café cube"
    result = oracle_check(corpus, GoldLexicon.load(gold_lexicon_path), k=6, beam=12)
    assert result.parse_coverage > 0.9 and result.accuracy > 0.5




def test_online_learner_learns_non_ascii_words(client) -> None:  # type: ignore[no-untyped-def]
    c, interaction = client
    for text in ["the café mug", "the grün box", "the red mug"]:
        assert c.post("/api/train", json={"scene": 0, "segment": 0, "text": text}).status_code == 200
    assert interaction.learner.wait(120)
    status = c.get("/api/status").json()
    assert status["errors"] == [] and interaction.learner.version == 3
    assert "café" in interaction.learner.model.lexicon.categories


def test_a_failing_example_leaves_the_model_unchanged_and_poisons_nothing(client, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    c, interaction = client
    learner = interaction.learner
    assert c.post("/api/train", json={"scene": 0, "segment": 0, "text": "the red mug"}).status_code == 200
    assert learner.wait(120)
    real_grow = learner_module.grow

    def grow(model, texts, settings):  # type: ignore[no-untyped-def]
        if any("zebra" in t for t in texts):
            raise RuntimeError("boom")
        return real_grow(model, texts, settings)

    monkeypatch.setattr(learner_module, "grow", grow)
    before = (learner.checksum(), list(learner.texts), learner.version)
    assert c.post("/api/train", json={"scene": 0, "segment": 1, "text": "the zebra mug"}).status_code == 200
    assert learner.wait(120)
    assert (learner.checksum(), learner.texts, learner.version) == before
    errors = c.get("/api/status").json()["errors"]
    assert len(errors) == 1 and "boom" in errors[0]
    # later examples, new words included, are learned as if the failed one had never come
    assert c.post("/api/train", json={"scene": 0, "segment": 1, "text": "the blue box"}).status_code == 200
    assert learner.wait(120)
    assert learner.version == before[2] + 1 and learner.texts[-1] == "the blue box"
    assert "box" in learner.model.lexicon.categories and len(c.get("/api/status").json()["errors"]) == 1
