"""Generation with trained models: every description resolves to its target; Table III's task; generate.py."""

from __future__ import annotations

import json
import logging
import subprocess
import sys

import pytest
from hydra import compose, initialize_config_dir

from lsp_torch.config import PROJECT_ROOT
from lsp_torch.evaluation.generation import generation_task
from lsp_torch.experiment import RunMismatchError, load_fold_model, prepare, train
from lsp_torch.generation.search import GenerationSettings, fit_generator
from lsp_torch.learning.data import make_instances
from lsp_torch.semantics.lexicon import RELATION_SUFFIX

CONF = str(PROJECT_ROOT / "conf")


def on_corpus(root) -> list[str]:  # type: ignore[no-untyped-def]
    """Overrides that train on a GRE3D3-layout folder."""
    return ["data=gre3d3", f"data.root={root}"]


def _compose(name: str, overrides: list[str]):  # type: ignore[no-untyped-def]
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose(name, overrides=overrides)


@pytest.fixture(scope="module")
def trained(small_corpus, tmp_path_factory):  # type: ignore[no-untyped-def]
    """LSP+det and LSP, two folds, two epochs, on four GRE3D3 scene groups."""
    run = tmp_path_factory.mktemp("gen_run")
    common = ["trainer.epochs=2", "trainer.eval_every=0", "trainer.progress=false", "folds=2", "n_jobs=1",
              *on_corpus(small_corpus), "logger=none", f"paths.cache_dir={run / 'cache'}"]  # fmt: skip
    for model in ("lsp_det", "lsp"):
        train(_compose("train", [*common, f"model={model}"]), run / model)
    return run, common


def test_every_description_is_resolved_by_lsp_to_a_denotation_holding_its_object(trained) -> None:  # type: ignore[no-untyped-def]
    run, common = trained
    cfg = _compose("train", common)
    corpus, perceived, folds = prepare(cfg)
    described = 0
    for fold in folds:
        model, blob = load_fold_model(run / "lsp_det", fold.index)
        tokens = [i.tokens for i in make_instances(corpus, fold.train, perceived, merge=False)]
        for mode in ("relational", "best"):
            gen = fit_generator(model, tokens, GenerationSettings(mode=mode))
            for rel, _ in gen.vocab.relation_phrases:  # the parser's reading: predicates of the phrase's words
                words = {gen.vocab.token(w).lemma for w in rel}
                assert gen.relation_predicates[rel], rel
                assert {r.removesuffix(RELATION_SUFFIX) for r in gen.relation_predicates[rel]} <= words, rel
            for sid in blob["test_scenes"]:
                feats = perceived[sid].features
                for seg in range(feats.num_segments):
                    d = gen.describe(feats, seg)
                    if d is None:
                        continue
                    described += 1
                    assert d.denotation[seg], (sid, seg, d.text)
                    again = model.predict(tuple(gen.vocab.token(w) for w in d.words), feats, one_object=False)
                    assert again is not None and bool(again.solution.root(again.structure)[seg] > 0.5), d.text
                    if mode == "relational" and d.relational:
                        assert d.parts["relation"] and d.landmark != seg
    assert described >= 8


def test_a_target_no_noun_phrase_picks_out_alone_is_still_described_by_a_relation(trained, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Where LSP resolves none of a target's noun phrases to it (picture 04f of Stars2), the relational
    descriptions built on its best phrases are still tried, and the one returned resolves to the target."""
    from lsp_torch.generation.search import Generator

    run, common = trained
    corpus, perceived, folds = prepare(_compose("train", common))
    model, blob = load_fold_model(run / "lsp_det", folds[0].index)
    tokens = [i.tokens for i in make_instances(corpus, folds[0].train, perceived, merge=False)]
    gen = fit_generator(model, tokens, GenerationSettings(mode="relational"))
    found = [(sid, seg, d) for sid in blob["test_scenes"] for seg in range(perceived[sid].features.num_segments)
             if (d := gen.describe(perceived[sid].features, seg)) is not None and d.relational]  # fmt: skip
    assert found
    phrases = Generator._segment_phrases
    described = 0
    for sid, seg, _ in found:
        def blind(self, scene, seg=seg):  # type: ignore[no-untyped-def]
            contains, unique, guesses = phrases(self, scene)
            return {**contains, seg: []}, {**unique, seg: None}, {**guesses, seg: contains[seg]}

        monkeypatch.setattr(Generator, "_segment_phrases", blind)
        d = gen.describe(perceived[sid].features, seg)
        monkeypatch.setattr(Generator, "_segment_phrases", phrases)
        if d is not None:
            described += 1
            assert d.relational and d.denotation[seg], (sid, seg, d.text)
    # not every one: without the target's unique phrase a landmark's own relational descriptions lose an option
    assert described >= 0.8 * len(found), (described, len(found))


def test_generation_task_writes_table3(trained, small_corpus, gold_lexicon_path, caplog, capsys) -> None:  # type: ignore[no-untyped-def]
    run, common = trained
    overrides = [*common, f"run_dir={run}", "task=generation",
                 f"data.gold_lexicon={gold_lexicon_path}"]  # fmt: skip
    with caplog.at_level(logging.INFO, logger="lsp_torch.evaluation.generation"):
        report = generation_task(_compose("evaluate", overrides))
    progress = [r.getMessage() for r in caplog.records if "held-out objects described" in r.getMessage()]
    assert [m.split(":")[0] for m in progress] == ["fold 0 lsp_det", "fold 0 lsp", "fold 1 lsp_det", "fold 1 lsp"]
    assert set(report["table3"]) == {"lsp_det", "lsp", "incremental", "human"}
    for v in ("lsp_det", "lsp"):  # weights chosen per fold from the grid, on that fold's training scenes
        assert [t["fold"] for t in report["tuned"][v]] == [0, 1]
        assert all(t["lsp_weight"] in (10.0, 30.0, 100.0) and t["relation_weight"] in (1.0, 3.0) and t["targets"]
                   for t in report["tuned"][v])  # fmt: skip
    for row in report["table3"].values():
        assert set(row) >= {"adjectives", "nouns", "relations", "nouns_relations", "unique", "dice"}
    for v in ("lsp_det", "lsp"):  # each row aggregates its model's judged descriptions, weighted by use
        ds = [d for d in report["descriptions"] if d["model"] == v]
        unique = sum(d["examples"] for d in ds if d["judged"]["unique"]) / sum(d["examples"] for d in ds)
        assert report["table3"][v]["unique"] == pytest.approx(unique), v
    assert report["table3"]["incremental"]["relations"] == 1.0  # the annotation's own relations
    assert report["examples"] == 48
    models = {d["model"] for d in report["descriptions"]}
    assert models == {"lsp_det", "lsp", "incremental"}
    assert len([d for d in report["descriptions"] if d["model"] == "lsp_det"]) == 8  # one per held-out scene
    json.dumps(report)
    capsys.readouterr()
    every = generation_task(_compose("evaluate", [*overrides, "task.objects=all", "task.variants=[lsp_det]",
                                                  "trainer.progress=true"]))  # fmt: skip
    assert "fold 1 lsp_det ranking weights" in capsys.readouterr().err  # the tuning's progress bar
    described = [d for d in every["descriptions"] if d["model"] == "lsp_det"]
    corpus, _, _ = prepare(_compose("evaluate", overrides))
    held = {d["scene"] for d in described}
    assert len(described) == sum(len(corpus.scenes[s].objects) for s in held) > 8  # every object, once
    assert {d["target"] for d in described if d["scene"] == "1"} == {o.id for o in corpus.scenes["1"].objects}
    assert every["table3"]["human"] == report["table3"]["human"]  # people described the targets only
    with pytest.raises(ValueError, match="task.objects"):
        generation_task(_compose("evaluate", [*overrides, "task.objects=some"]))


@pytest.mark.slow
def test_generate_cli(trained, small_corpus) -> None:  # type: ignore[no-untyped-def]
    run, _ = trained

    def cli(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "generate.py", f"run_dir={run / 'lsp_det'}", *args], cwd=PROJECT_ROOT,
                              capture_output=True, text=True, timeout=600)  # fmt: skip

    ok = cli("scene=1", "target=o1")
    assert ok.returncode == 0, ok.stderr[-2000:]
    assert ok.stdout.strip() and len(ok.stdout.split()) >= 2
    image = small_corpus / "stimuli_clean" / "2.png"
    point = cli(f"image={image}", "x=190", "y=285")
    assert point.returncode == 0, point.stderr[-2000:]
    bad = cli("scene=999", "target=o1")
    assert bad.returncode == 2 and "no scene '999'" in bad.stderr
    bad_target = cli("scene=1", "target=o9")
    assert bad_target.returncode == 2 and "o9" in bad_target.stderr


def test_a_run_is_not_evaluated_on_its_own_training_scenes(trained) -> None:  # type: ignore[no-untyped-def]
    """Folds depend on the seed: loading fold 0's model to test on fold 1's scenes (which it trained on) fails."""
    run, common = trained
    _, blob0 = load_fold_model(run / "lsp_det", 0, held_out=None)
    _, blob1 = load_fold_model(run / "lsp_det", 1, held_out=None)
    load_fold_model(run / "lsp_det", 0, held_out=set(blob0["test_scenes"]))
    with pytest.raises(RunMismatchError, match="trained on"):
        load_fold_model(run / "lsp_det", 0, held_out=set(blob1["test_scenes"]))


def test_an_evaluation_of_a_train_run_uses_its_folds_instead_of_training_again(trained) -> None:  # type: ignore[no-untyped-def]
    """``evaluate.py run_dir=RUN`` where RUN is ``train.py``'s run of LSP+det with the same settings: its own
    folds serve as the lsp_det variant; a variant trained otherwise (LSP) is not taken from them."""
    from lsp_torch.evaluation.denotation import _trained_as, _variant_cfg, ensure_variants
    from lsp_torch.run_folder import fingerprint, first_difference

    run, common = trained
    cfg = _compose("evaluate", [*common, f"run_dir={run / 'lsp_det'}"])
    _, _, folds = prepare(cfg)
    assert _trained_as(run / "lsp_det", _variant_cfg(cfg, "lsp_det"), folds)
    assert not _trained_as(run / "lsp_det", _variant_cfg(cfg, "lsp"), folds)
    stamps = {p: p.stat().st_mtime_ns for p in (run / "lsp_det").rglob("model.pt")}
    assert ensure_variants(cfg, run / "lsp_det", ["lsp_det"], folds) == {"lsp_det": run / "lsp_det"}
    assert not (run / "lsp_det" / "lsp_det").exists()  # nothing trained
    assert {p: p.stat().st_mtime_ns for p in (run / "lsp_det").rglob("model.pt")} == stamps
    assert ensure_variants(cfg, run, ["lsp_det", "lsp"], folds) == {"lsp_det": run / "lsp_det", "lsp": run / "lsp"}
    # a generated corpus: train.py names it by its generator settings, and the variant is matched the same way
    data = ["data=synthetic_biased", "data.generator.scenes=30", "data.generator.relational_share=0.5"]
    by_generator = _variant_cfg(_compose("evaluate", data), "lsp_det", by_generator=True)
    assert first_difference(fingerprint(_compose("train", data)), fingerprint(by_generator)) is None
    assert first_difference(fingerprint(_compose("train", data[:2])), fingerprint(by_generator)) is not None
