import json
import subprocess
import sys

import pytest

from lsp_torch.config import PROJECT_ROOT
from lsp_torch.data import Corpus
from lsp_torch.data.gold import GoldLexicon, gold_category, gold_relation
from lsp_torch.evaluation.oracle import oracle_check


def test_gold_lexicon_word_meanings(gold_lexicon_path):
    g = GoldLexicon.load(gold_lexicon_path)
    assert g.category(["sphere"]) == ("type", "ball")
    assert g.category(["little"]) == ("size", "small")
    assert g.relation(["atop"]) == "on-top-of"
    assert g.relation(["top"]) == "on-top-of"  # only in "on top of"
    assert g.relation(["front"]) == "in-front-of"
    assert g.relation(["of"]) is None  # in many relations' phrases


def test_gold_relations_and_locations(gre3d3):
    s = gre3d3.scenes["1"]  # o0 blue cube left, o1 green ball on o2 blue cube right
    on = gold_relation(s, "on-top-of")
    assert on[1, 2] and not on[2, 1] and not on[1, 0]
    assert gold_relation(s, "below")[2, 1]
    assert gold_relation(s, "left-of")[0, 2]
    assert gold_category(s, "location", "right").tolist() == [False, False, True]  # the ball is a hair left of it
    assert gold_category(s, "location", "left").tolist() == [True, False, False]
    assert gold_category(s, "location", "top").tolist() == [False, True, False]


def _subset(corpus: Corpus, n: int) -> Corpus:
    rel = [e for e in corpus.examples if e.relational][:n]
    cat = [e for e in corpus.examples if not e.relational][:n]
    return Corpus(corpus.root, corpus.name, corpus.scenes, rel + cat, [])


def test_oracle_on_a_sample(gre3d3, gold_lexicon_path):
    r = oracle_check(_subset(gre3d3, 40), GoldLexicon.load(gold_lexicon_path), weights={"skip": -1.0})
    assert r.parse_coverage == 1.0
    assert r.accuracy >= 0.9 and r.accuracy_relational >= 0.85
    assert r.accuracy_det <= r.accuracy_det_relational_reading + 1e-9


@pytest.mark.slow
def test_evaluate_oracle_command_on_gre3d3(tmp_path):
    out = tmp_path / "oracle.json"
    subprocess.run([sys.executable, "evaluate.py", "task=oracle", "data=gre3d3", f"report_path={out}"],
                   cwd=PROJECT_ROOT, check=True, capture_output=True, text=True)  # fmt: skip
    report = json.loads(out.read_text())
    assert set(report["oracle"]) >= {"parse_coverage", "accuracy", "accuracy_relational", "accuracy_det"}
    assert set(report["lexicon"]) == {"entries", "categories", "relations"}
    assert report["oracle"]["parse_coverage"] >= 0.98
    assert report["oracle"]["accuracy"] >= 0.90 and report["oracle"]["accuracy_relational"] >= 0.85


def test_evaluate_perception_command_on_gre3d3(tmp_path):
    out = tmp_path / "perception.json"
    run = subprocess.run(
        [sys.executable, "evaluate.py", "task=perception", "data=gre3d3", f"report_path={out}",
         f"paths.cache_dir={tmp_path / 'cache'}"],
        cwd=PROJECT_ROOT, check=True, capture_output=True, text=True,
    )  # fmt: skip
    assert "object_recall" in run.stdout
    seg = json.loads(out.read_text())["segmentation"]
    assert seg["object_recall"] >= 0.97 and seg["object_precision"] >= 0.90 and seg["target_recall"] >= 0.95
    assert seg["examples_without_target_segment"] == 0 and seg["pointing_agreement"] >= 0.95
