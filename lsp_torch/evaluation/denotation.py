"""Tables I and II of the seed paper on held-out folds, with the baselines and the probes.

Table I: denotation accuracy on full statements of LSP+det under each reading of "the" (``lsp_det`` is the
paper's literal reading), LSP, random and a scene-memorising baseline. Table II: the first noun phrase of each
statement, the same LSP models (trained on full statements), the per-phrase SVM (trained on first noun
phrases) and random. Models come from ``run_dir/<model>/fold<k>/model.pt``; a variant without them is trained
first, with the same data, split, segmentation and seed.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig, OmegaConf

from lsp_torch.config import PROJECT_ROOT, data_root, gold_lexicon_path, resolve_path
from lsp_torch.evaluation.baselines import PhraseSVM, memorise_accuracy, random_accuracy
from lsp_torch.evaluation.gold import GoldLexicon
from lsp_torch.evaluation.probes import ProbePool
from lsp_torch.experiment import check_run, fold_model_path, load_fold_model, prepare, train
from lsp_torch.learning.data import Instance, make_instances
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.trainer import evaluate_instances
from lsp_torch.semantics.phrases import first_noun_phrase

__all__ = ["denotation_task", "ensure_variants", "VARIANTS"]

log = logging.getLogger(__name__)
VARIANTS = ("lsp_det", "lsp_det_relational", "lsp_det_soft", "lsp")


def _variant_cfg(cfg: DictConfig, variant: str) -> DictConfig:
    """The training config of one model variant, sharing data, split, segmentation, seed and the trainer's
    settings with ``cfg`` (``task.train_overrides`` come last)."""
    overrides = [f"model={variant}", f"split={cfg.split}", f"seed={cfg.seed}", f"folds={cfg.folds}",
                 f"segmentation={cfg.segmentation.mode}", f"data={cfg.data.name}", f"data.root={data_root(cfg)}",
                 f"data.gold_lexicon={gold_lexicon_path(cfg)}",
                 f"paths.cache_dir={resolve_path(cfg.paths.cache_dir)}", f"solver={cfg.solver.name}"]  # fmt: skip
    overrides += [f"trainer.{k}={v}" for k, v in cfg.trainer.items() if k not in ("resume", "overwrite")]
    overrides += list(cfg.task.get("train_overrides", []))
    if GlobalHydra.instance().is_initialized():
        return compose("train", overrides=overrides)
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=overrides)


def ensure_variants(cfg: DictConfig, run_dir: Path, variants: list[str], folds: list) -> None:
    """Every variant's fold models in ``run_dir/<variant>``: trained where missing, and where present checked
    to come from the config this evaluation asks for (``RunFolderError`` otherwise)."""
    for v in variants:
        vdir = Path(run_dir) / v
        vcfg = _variant_cfg(cfg, v)
        if all(fold_model_path(vdir, f.index).is_file() for f in folds):
            check_run(vcfg, vdir, folds)
        else:
            log.info("training %s into %s", v, vdir)
            train(vcfg, vdir)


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


def denotation_task(cfg: DictConfig) -> dict:
    run_dir = resolve_path(cfg.run_dir) if cfg.get("run_dir") else resolve_path(cfg.paths.output_dir) / "denotation"
    variants = list(cfg.task.get("variants", VARIANTS))
    corpus, perceived, folds = prepare(cfg)
    features = {sid: p.features for sid, p in perceived.items()}
    gold = GoldLexicon.load(gold_lexicon_path(cfg))
    ensure_variants(cfg, Path(run_dir), variants, folds)
    t1: dict[str, list[float]] = {v: [] for v in [*variants, "random", "memorise"]}
    t2: dict[str, list[float]] = {v: [] for v in [*variants, "svm", "random"]}
    rel: dict[str, list[tuple[float, int]]] = {v: [] for v in variants}
    sizes: list[int] = []
    probes = ProbePool()
    for fold in folds:
        test = make_instances(corpus, fold.test, perceived)
        train_set = make_instances(corpus, fold.train, perceived)
        test_np, train_np = _first_np(test), _first_np(train_set)
        sizes.append(sum(i.weight for i in test))
        for v in variants:
            model, _ = load_fold_model(Path(run_dir) / v, fold.index, cfg.solver.name, {i.scene_id for i in test})
            full = evaluate_instances(model, test, features)
            t1[v].append(full["accuracy"])
            rel[v].append((full["accuracy_relational"], full["relational_examples"]))
            t2[v].append(evaluate_instances(model, test_np, features)["accuracy"])
            if v == cfg.task.get("probe_model", "lsp_det"):
                held = sorted({i.scene_id for i in test})
                probes.add(model, gold, [(corpus.scenes[s], perceived[s]) for s in held])
        t1["random"].append(random_accuracy(test, features))
        t1["memorise"].append(memorise_accuracy(train_set, test, features))
        train_scenes = sorted({i.scene_id for i in train_set})
        svm = PhraseSVM(FeatureNormalizer.fit([features[s] for s in train_scenes]), seed=int(cfg.seed))
        t2["svm"].append(svm.fit(train_np, features).accuracy(test_np, features))
        t2["random"].append(random_accuracy(test_np, features))
    report = {
        "table1": {k: _table(v, sizes) for k, v in t1.items()},
        "table2": {k: _table(v, sizes) for k, v in t2.items()},
        "relational": {v: sum(a * n for a, n in rs) / max(sum(n for _, n in rs), 1) for v, rs in rel.items()},
        "split": cfg.split,
        "segmentation": cfg.segmentation.mode,
        "examples": sum(sizes),
        "probes": probes.report(),
        "run_dir": str(run_dir),
        "config": OmegaConf.to_container(cfg.task, resolve=True),
    }
    return report
