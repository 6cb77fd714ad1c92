"""Tables I and II of the seed paper on held-out folds, with the baselines and the probes.

Table I: denotation accuracy on full statements of LSP+det under each reading of "the" (``lsp_det`` is the
paper's literal reading), LSP, random and a scene-memorising baseline. Table II: the first noun phrase of each
statement, the same LSP models (trained on full statements), the per-phrase SVM (trained on first noun
phrases) and random. Models come from ``run_dir/<model>/fold<k>/model.pt``; a variant without them is trained
first, with the same data, split, segmentation and seed.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path
from typing import Any

import numpy as np
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig, OmegaConf

from lsp_torch.config import PROJECT_ROOT, data_root, gold_lexicon_path, resolve_path
from lsp_torch.data.corpus import Corpus
from lsp_torch.data.gold import GoldLexicon
from lsp_torch.evaluation.all_objects import SurfaceForms, Templated, describe_all, score_rows, target_of
from lsp_torch.evaluation.baselines import PhraseSVM, SceneClassifier, memorise_accuracy, random_accuracy
from lsp_torch.evaluation.probes import ProbePool
from lsp_torch.experiment import check_run, fold_model_path, load_fold_model, prepare, train
from lsp_torch.learning.data import Instance, make_instances
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.trainer import evaluate_instances
from lsp_torch.run_folder import RunFolderError, check_fold, flatten
from lsp_torch.semantics.phrases import first_noun_phrase
from lsp_torch.semantics.tokens import tokenize_many

__all__ = ["denotation_task", "ensure_variants", "VARIANTS"]

log = logging.getLogger(__name__)
VARIANTS = ("lsp_det", "lsp_det_relational", "lsp_det_soft", "lsp")


#: Config nodes a variant trained on demand takes from the evaluation's config, every setting of them (with
#: ``trainer.resume`` and ``trainer.overwrite``: an interrupted evaluation continues its variants' folds).
SHARED_NODES = ("trainer", "segmentation", "features", "parser")
#: A key an override path can name, and the characters a dict key in an override value must escape.
_NAME = re.compile(r"[A-Za-z_][\w\-]*")
_ESCAPE = re.compile(r"[\\()\[\]{}:=, \t]")


def _variant_cfg(cfg: DictConfig, variant: str, by_generator: bool = False) -> DictConfig:
    """The training config of one model variant, sharing data, split, seed, the processes and threads it may
    use, and every setting of the trainer, segmentation, features and parser with ``cfg``
    (``task.train_overrides`` come last). The corpus is named by its folder, or with ``by_generator`` a
    generated corpus by its generator settings, as a ``train.py`` run names it."""
    overrides = [f"model={variant}", f"split={cfg.split}", f"seed={cfg.seed}", f"folds={cfg.folds}",
                 f"dev_folds={int(cfg.get('dev_folds') or 0)}", f"dev_splits={int(cfg.get('dev_splits') or 1)}",
                 f"segmentation={cfg.segmentation.mode}",
                 f"data={cfg.data.name}",
                 f"paths.cache_dir={resolve_path(cfg.paths.cache_dir)}", f"solver={cfg.solver.name}",
                 f"n_jobs={cfg.n_jobs}", f"torch_threads={cfg.torch_threads}"]  # fmt: skip
    if by_generator and cfg.data.get("generator") is not None and cfg.data.get("root") is None:
        generator = flatten(OmegaConf.to_container(cfg.data.generator, resolve=True))  # type: ignore[arg-type]
        overrides += [f"data.generator.{k}={_override_value(v)}" for k, v in generator.items()]
    else:
        overrides += [f"data.root={data_root(cfg)}", f"data.gold_lexicon={gold_lexicon_path(cfg)}"]
    base, asked = _shared(_compose_train(overrides)), _shared(cfg)
    overrides += [_override(k, v) for k, v in asked.items() if base.get(k) != v]
    return _compose_train([*overrides, *cfg.task.get("train_overrides", [])])


def _shared(cfg: DictConfig) -> dict[str, Any]:
    return {f"{node}.{k}": v for node in SHARED_NODES
            for k, v in _overridable(OmegaConf.to_container(cfg[node], resolve=True)).items()}  # type: ignore[arg-type]  # fmt: skip


def _overridable(node: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``flatten``, except that a mapping with a key an override path cannot name (the parse features of
    ``parser.init_weights``: ``type:ADP:(N\\N)/NP``) stays one value, written as a dict."""
    out: dict[str, Any] = {}
    for key, value in node.items():
        if isinstance(value, dict) and all(_NAME.fullmatch(str(k)) for k in value):
            out.update(_overridable(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _override(key: str, value: Any) -> str:
    """The override that sets ``key`` to ``value``; a dict is merged into the node (``++``: it may add keys)."""
    return f"++{key}={_override_value(value)}" if isinstance(value, dict) else f"{key}={_override_value(value)}"


def _override_value(value: Any) -> str:
    """``value`` as Hydra's override grammar reads it back."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, list | tuple):
        return "[" + ",".join(_override_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ",".join(f"{_ESCAPE.sub(_escaped, str(k))}:{_override_value(v)}" for k, v in value.items()) + "}"
    return "'" + str(value).replace("'", "\\'") + "'"


def _escaped(match: re.Match[str]) -> str:
    return "\\" + match.group(0)


def _compose_train(overrides: list[str]) -> DictConfig:
    if GlobalHydra.instance().is_initialized():
        return compose("train", overrides=overrides)
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=overrides)


def ensure_variants(cfg: DictConfig, run_dir: Path, variants: list[str], folds: list) -> dict[str, Path]:
    """The folder of every variant's fold models: ``run_dir/<variant>``, trained where missing and where present
    checked to come from the config this evaluation asks for (``RunFolderError`` otherwise); or ``run_dir``
    itself when it is a ``train.py`` run of that variant with that config, so that it is not trained twice."""
    dirs = {}
    for v in variants:
        vdir = Path(run_dir) / v
        vcfg = _variant_cfg(cfg, v)
        if _has_folds(vdir, folds):
            check_run(vcfg, vdir, folds)
        elif _has_folds(Path(run_dir), folds) and any(_trained_as(Path(run_dir), c, folds)
                                                       for c in (vcfg, _variant_cfg(cfg, v, by_generator=True))):
            log.info("%s: the folds of %s itself (trained with the same config)", v, run_dir)
            vdir = Path(run_dir)
        else:
            log.warning("no fold models of %s under %s: training them into %s now (to evaluate only some "
                        "variants, name them: 'task.variants=[...]')", v, run_dir, vdir)
            train(vcfg, vdir)
        dirs[v] = vdir
    return dirs


def _has_folds(run_dir: Path, folds: list) -> bool:
    return all(fold_model_path(run_dir, f.index).is_file() for f in folds)


def _trained_as(run_dir: Path, cfg: DictConfig, folds: list) -> bool:
    """Whether every fold of ``run_dir`` was trained with ``cfg``'s deciding settings."""
    try:
        for fold in folds:
            check_fold(run_dir / f"fold{fold.index}", cfg)
    except RunFolderError:
        return False
    return True


def _first_np(instances: list[Instance]) -> list[Instance]:
    out = []
    for inst in instances:
        toks = first_noun_phrase(inst.tokens)
        text = " ".join(t.text for t in toks)
        out.append(Instance(text, toks, inst.scene_id, inst.gold, inst.target, inst.weight, inst.relational, inst.rows))
    return out


def _table(per_fold: list[float], sizes: list[int]) -> dict[str, Any]:
    return {
        "per_fold": per_fold,
        "overall": sum(a * n for a, n in zip(per_fold, sizes, strict=True)) / max(sum(sizes), 1),
    }


def _templated_instances(rows: list[Templated], perceived: dict) -> list[Instance]:
    """The templated descriptions as held-out instances: the target is the object's segment."""
    out = []
    for row, toks in zip(rows, tokenize_many([r.text for r in rows]), strict=True):
        p = perceived[row.scene_id]
        seg = p.segment_of(row.object_id)
        gold = np.zeros(p.num_segments, dtype=bool)
        gold[seg] = True
        out.append(Instance(row.text, toks, row.scene_id, gold, seg, 1, row.relational, ()))
    return out


class _AllObjects:
    """Rows of the all-objects evaluation, filled fold by fold, with each model's answers."""

    def __init__(self, corpus: Corpus, perceived: dict, gold_lexicon: Path, names: list[str],
                 min_uses: int = 1) -> None:  # fmt: skip
        self.corpus, self.perceived = corpus, perceived
        self.surface = SurfaceForms.from_corpus(corpus, gold_lexicon, min_uses)
        self.targets = target_of(corpus)
        self.rows: list[Templated] = []
        self.folds: list[int] = []
        self.correct: dict[str, list[float]] = {n: [] for n in names}
        self.picked_target: dict[str, list[float]] = {n: [] for n in names}
        self.answers: dict[str, list[int | None]] = {n: [] for n in names}
        self.skipped: list[tuple[str, str, str]] = []

    def fold(self, index: int, scenes: set[str]) -> list[Instance]:
        got = describe_all(self.corpus, scenes, self.surface,
                           lambda sid, oid: self.perceived[sid].segment_of(oid) is not None)  # fmt: skip
        self.rows += got.rows
        self.folds += [index] * len(got.rows)
        self.skipped += got.skipped
        return _templated_instances(got.rows, self.perceived)

    def answer(self, name: str, instances: list[Instance], picks: list[int | None]) -> None:
        """One model's answer (a segment, or None) for each of this fold's instances."""
        for inst, pick in zip(instances, picks, strict=True):
            target_seg = self.perceived[inst.scene_id].segment_of(self.targets.get(inst.scene_id, ""))
            self.correct[name].append(float(pick == inst.target))
            self.picked_target[name].append(float(pick is not None and pick == target_seg))
            self.answers[name].append(pick)

    def expect(self, name: str, instances: list[Instance], features: dict) -> None:
        """A uniform random pick, as its expected accuracy."""
        for inst in instances:
            e = features[inst.scene_id].num_segments
            target_seg = self.perceived[inst.scene_id].segment_of(self.targets.get(inst.scene_id, ""))
            self.correct[name].append(1.0 / e)
            self.picked_target[name].append(1.0 / e if target_seg is not None else 0.0)
            self.answers[name].append(None)

    def report(self) -> dict[str, Any]:
        is_target = [r.object_id == self.targets.get(r.scene_id) for r in self.rows]
        no_unique = sum(1 for *_, why in self.skipped if why != "no segment")
        out: dict[str, Any] = {
            n: score_rows(self.rows, self.correct[n], self.picked_target[n], is_target, self.folds, no_unique)
            for n in self.correct
        }
        out["no_segment"] = sum(1 for *_, why in self.skipped if why == "no segment")
        out["surface_forms"] = {"values": {f"{a}={v}": w for (a, v), w in self.surface.values.items()},
                                "relations": self.surface.relations,
                                "uses": {"=".join(k): n for k, n in sorted(self.surface.uses.items())}}  # fmt: skip
        segments = [self.perceived[r.scene_id].segment_of(r.object_id) for r in self.rows]
        rows = zip(self.rows, is_target, self.folds, segments, strict=True)
        out["rows"] = [{"scene": r.scene_id, "object": r.object_id, "text": r.text, "relational": r.relational,
                        "target": t, "fold": f, "segment": s, **{n: self.answers[n][i] for n in self.answers}}
                       for i, (r, t, f, s) in enumerate(rows)]  # fmt: skip
        return out


def _picks(result: dict) -> list[int | None]:
    return [p["predicted"][0] if len(p["predicted"]) == 1 else None for p in result["predictions"]]


def _tables(t1: dict[str, list[float]], t2: dict[str, list[float]], rel: dict[str, list[tuple[float, int]]],
            sizes: list[int]) -> dict[str, Any]:  # fmt: skip
    """Tables I and II from per-fold accuracies (weighted by the folds' sizes), relational accuracy, and each
    variant's margin over the language-free baseline."""
    report: dict[str, Any] = {
        "table1": {k: _table(v, sizes) for k, v in t1.items()},
        "table2": {k: _table(v, sizes) for k, v in t2.items()},
        "relational": {v: sum(a * n for a, n in rs) / max(sum(n for _, n in rs), 1) for v, rs in rel.items()},
    }
    report["over_no_language"] = {v: report["table1"][v]["overall"] - report["table1"]["no_language"]["overall"]
                                  for v in rel}  # fmt: skip
    return report


def denotation_task(cfg: DictConfig) -> dict:
    """Tables I and II with the baselines and probes, and the all-objects evaluation (``task.tables=false``:
    the all-objects evaluation alone, as ``task=all_objects``)."""
    run_dir = resolve_path(cfg.run_dir) if cfg.get("run_dir") else resolve_path(cfg.paths.output_dir) / "denotation"
    variants = list(cfg.task.get("variants", VARIANTS))
    tables = bool(cfg.task.get("tables", True))
    corpus, perceived, folds = prepare(cfg)
    features = {sid: p.features for sid, p in perceived.items()}
    gold = GoldLexicon.load(gold_lexicon_path(cfg))
    dirs = ensure_variants(cfg, Path(run_dir), variants, folds)
    t1: dict[str, list[float]] = {v: [] for v in [*variants, "no_language", "random", "memorise"]}
    t2: dict[str, list[float]] = {v: [] for v in [*variants, "svm", "no_language", "random"]}
    rel: dict[str, list[tuple[float, int]]] = {v: [] for v in variants}
    every = _AllObjects(corpus, perceived, gold_lexicon_path(cfg), [*variants, "no_language", "random"],
                        int(cfg.task.get("min_uses", 1)))
    sizes: list[int] = []
    probes = ProbePool()
    for fold in folds:
        test = make_instances(corpus, fold.test, perceived)
        train_set = make_instances(corpus, fold.train, perceived)
        test_np, train_np = _first_np(test), _first_np(train_set)
        held = sorted({i.scene_id for i in test})
        templated = every.fold(fold.index, set(held))
        sizes.append(sum(i.weight for i in test))
        for v in variants:
            model, _ = load_fold_model(dirs[v], fold.index, cfg.solver.name, {i.scene_id for i in test})
            every.answer(v, templated, _picks(evaluate_instances(model, templated, features)))
            if not tables:
                continue
            full = evaluate_instances(model, test, features)
            t1[v].append(full["accuracy"])
            rel[v].append((full["accuracy_relational"], full["relational_examples"]))
            t2[v].append(evaluate_instances(model, test_np, features)["accuracy"])
            if v == cfg.task.get("probe_model", "lsp_det"):
                probes.add(model, gold, [(corpus.scenes[s], perceived[s]) for s in held])
        train_scenes = sorted({i.scene_id for i in train_set})
        normalizer = FeatureNormalizer.fit([features[s] for s in train_scenes])
        prior = SceneClassifier(normalizer, seed=int(cfg.seed)).fit(train_set, features)
        every.answer("no_language", templated, [prior.choose(features[i.scene_id]) for i in templated])
        every.expect("random", templated, features)
        if not tables:
            continue
        t1["no_language"].append(prior.accuracy(test, features))
        t1["random"].append(random_accuracy(test, features))
        t1["memorise"].append(memorise_accuracy(train_set, test, features))
        svm = PhraseSVM(normalizer, seed=int(cfg.seed))
        t2["svm"].append(svm.fit(train_np, features).accuracy(test_np, features))
        t2["no_language"].append(prior.accuracy(test_np, features))
        t2["random"].append(random_accuracy(test_np, features))
    report = _tables(t1, t2, rel, sizes) if tables else {}
    report["all_objects"] = every.report()
    report.update({
        "split": cfg.split,
        "dev_folds": int(cfg.get("dev_folds") or 0),  # > 0: every figure is on development folds
        "dev_splits": int(cfg.get("dev_splits") or 1),
        "segmentation": cfg.segmentation.mode,
        "examples": sum(sizes),
        "probes": probes.report() if tables else {},
        "run_dir": str(run_dir),
        "config": OmegaConf.to_container(cfg.task, resolve=True),
    })  # fmt: skip
    return report
