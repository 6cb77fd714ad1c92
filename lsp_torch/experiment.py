"""``train(cfg) -> metrics``: k-fold cross-validation of one model variant, as a plain function.

Per fold: a lexicon induced from the training utterances, feature normalisation fitted on the training scenes,
an LSP model trained by the M³N subgradient method, checkpoints after every epoch (``trainer.resume=true``
continues from the last one), the final model with its lexicon, normalisation and resolved config, TensorBoard
curves, and held-out denotation accuracy. ``python train.py`` is a thin Hydra wrapper around this.
"""

from __future__ import annotations

import json
import logging
import os
import pickle
import random
from collections.abc import Collection
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from lsp_torch.config import corpus_from_cfg, folds_from_cfg, perceiver_from_cfg, resolve_path, validate_train_cfg
from lsp_torch.data.corpus import Corpus, CorpusError
from lsp_torch.data.folds import Fold
from lsp_torch.errors import InputError, first_line
from lsp_torch.io import atomic_torch_save, atomic_write_json, atomic_write_text
from lsp_torch.learning.data import Instance, make_instances
from lsp_torch.learning.model import LSPModel, ModelSettings
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.tb_logger import TensorBoardLogger
from lsp_torch.learning.trainer import Trainer, TrainerSettings, evaluate_instances
from lsp_torch.perception.scene import PerceivedScene
from lsp_torch.run_folder import WriterLock, check_fold, clear_fold, record_fold, watch_parent
from lsp_torch.semantics.lexicon import induce_lexicon
from lsp_torch.semantics.tokens import Token, known_tokens, remember_tokens, tokenize_many
from lsp_torch.settings import settings_from

__all__ = ["train", "check_run", "prepare", "fold_model_path", "load_fold_model", "model_settings", "trainer_settings",
           "METRIC"]  # fmt: skip

log = logging.getLogger(__name__)
MODEL_FILE = "model.pt"
#: The metric ``train`` returns for sweepers to optimise (held-out denotation accuracy, micro-averaged).
METRIC = "accuracy"


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def set_threads(cfg: DictConfig) -> None:
    """This process's intra-op threads (``torch_threads``): a scene's tensors are small, so one thread beats
    several (3x on a scene's classifier scores), and fold processes share the cores."""
    torch.set_num_threads(int(cfg.get("torch_threads", 1)))


def model_settings(cfg: DictConfig) -> ModelSettings:
    return settings_from(ModelSettings, cfg.model, cfg.parser)


def block_powers(cfg: DictConfig) -> dict[str, float] | None:
    """``model.block_power``: how the feature normaliser scales each category feature block."""
    bp = cfg.model.get("block_power")
    return {str(k): float(v) for k, v in bp.items()} if bp else None


def trainer_settings(cfg: DictConfig) -> TrainerSettings:
    return settings_from(TrainerSettings, cfg.trainer, seed=cfg.seed)


def fold_model_path(run_dir: Path, fold: int) -> Path:
    return run_dir / f"fold{fold}" / MODEL_FILE


class RunMismatchError(InputError):
    """A saved fold model held out other scenes than the fold it is evaluated on (another seed, split or k)."""


def load_fold_model(
    run_dir: Path, fold: int, solver: str = "lp", held_out: Collection[str] | None = None
) -> tuple[LSPModel, dict]:
    """A fold's saved model and its record. With ``held_out`` (the scenes the caller will test on), a model that
    trained on any of them is refused: folds depend on the seed, so a run evaluated with another seed would
    otherwise be scored on its own training scenes."""
    path = fold_model_path(run_dir, fold)
    if not path.is_file():
        raise RunMismatchError(f"{path}: missing; train the run first (python train.py run_dir={run_dir})")
    try:
        blob = torch.load(path, weights_only=False)
        model = LSPModel.from_state_dict(blob["model"], solver)
    except (RuntimeError, KeyError, ValueError, EOFError, pickle.UnpicklingError) as e:
        raise RunMismatchError(f"{path}: not a fold model this version can read ({first_line(e)})") from e
    if held_out is not None and (seen := sorted(set(held_out) - set(blob["test_scenes"]))):
        saved = blob.get("config", {})
        raise RunMismatchError(
            f"{path}: fold {fold} of this configuration tests on scenes {seen} that this model trained on; "
            f"evaluate the run with the settings it was trained with (seed={saved.get('seed')}, "
            f"split={saved.get('split')}, folds={saved.get('folds')})"
        )
    return model, blob


def prepare(cfg: DictConfig) -> tuple[Corpus, dict[str, PerceivedScene], list[Fold]]:
    """Corpus, folds, and perceived scenes (segmentation and features, cached); a corpus without a usable
    description or too few groups for ``folds`` is refused before anything is perceived."""
    corpus = corpus_from_cfg(cfg)
    if not corpus.examples:
        raise CorpusError(f"{corpus.root}: no usable description ({len(corpus.skipped)} rows skipped)")
    folds = folds_from_cfg(corpus, cfg)
    perceiver = perceiver_from_cfg(cfg)
    perceived = {sid: perceiver(scene) for sid, scene in corpus.scenes.items()}
    return corpus, perceived, folds


def _build_model(cfg: DictConfig, corpus: Corpus, fold: Fold, perceived: dict[str, PerceivedScene]) -> LSPModel:
    settings = model_settings(cfg)
    lexicon = induce_lexicon([corpus.examples[i].text for i in fold.train], settings.determiners,
                             float(cfg.parser.min_tag_share), tuple(cfg.parser.noun_categories),
                             bool(cfg.parser.locations))  # fmt: skip
    train_scenes = sorted({corpus.examples[i].scene_id for i in fold.train})
    normalizer = FeatureNormalizer.fit([perceived[s].features for s in train_scenes], block_powers(cfg))
    any_scene = next(iter(perceived.values())).features
    return LSPModel(
        lexicon,
        normalizer,
        int(any_scene.cat.shape[1]),
        int(any_scene.rel.shape[2]),
        settings,
        cfg.solver.name,
        seed=int(cfg.seed) * 1000 + fold.index,
        init_scale=float(cfg.model.init_scale),
    )


def _hparams(cfg: DictConfig) -> dict[str, Any]:
    return {
        "model": cfg.model.name, "determiners": cfg.model.determiners, "reading": cfg.model.reading,
        "split": cfg.split, "dev_folds": int(cfg.get("dev_folds") or 0), "segmentation": cfg.segmentation.mode,
        "seed": int(cfg.seed), "lr": float(cfg.trainer.lr),
        "l2": float(cfg.trainer.l2), "epochs": int(cfg.trainer.epochs), "beam": int(cfg.parser.beam),
        "l2_relations": float(cfg.trainer.l2 if cfg.trainer.l2_relations is None else cfg.trainer.l2_relations),
        "k_train": int(cfg.model.k_train), "solver": cfg.solver.name, "data": cfg.data.name,
        "exclusivity": float(cfg.trainer.exclusivity.weight), "knowledge_loss": float(cfg.trainer.knowledge_loss),
        "exclusivity.relations": float(cfg.trainer.exclusivity.relations),
        "explanation_labels.relations": float(cfg.trainer.explanation_labels.relations),
        "explanation_labels.categories": float(cfg.trainer.explanation_labels.categories),
        "explanation_labels.presupposed": float(cfg.trainer.explanation_labels.presupposed),
        "shape_bias": ",".join(cfg.trainer.shape_bias.ignore), "object_kind": float(cfg.trainer.object_kind.weight),
        "shape_bias.adjectives": ",".join(cfg.trainer.shape_bias.adjectives),
        "calibration.rounds": int(cfg.trainer.calibration.rounds),
        "proximity_relations": bool(cfg.features.proximity_relations),
    }  # fmt: skip


def train_fold(
    cfg: DictConfig, corpus: Corpus, perceived: dict[str, PerceivedScene], fold: Fold, run_dir: Path
) -> tuple[LSPModel, list[Instance], dict[str, Any]]:
    """Train (or resume, or load a finished) model for one fold and evaluate it on the held-out part."""
    fold_dir = run_dir / f"fold{fold.index}"
    fold_dir.mkdir(parents=True, exist_ok=True)
    train_set = make_instances(corpus, fold.train, perceived)
    test_set = make_instances(corpus, fold.test, perceived)
    features = {sid: p.features for sid, p in perceived.items()}
    final = fold_dir / MODEL_FILE
    result = None
    if final.is_file():  # reused only after run_folder.check_fold found the same deciding config
        model, blob = load_fold_model(run_dir, fold.index, cfg.solver.name, {i.scene_id for i in test_set})
        history = blob["history"]
        log.info("fold %d: loaded the finished model from %s", fold.index, final)
    else:
        record_fold(fold_dir, cfg)
        model = _build_model(cfg, corpus, fold, perceived)
        logger = None
        if cfg.logger.enabled:
            samples = train_set[: int(cfg.logger.samples)]
            logger = TensorBoardLogger(run_dir / "tensorboard" / f"fold{fold.index}", samples, perceived,
                                       {sid: s.clean_image for sid, s in corpus.scenes.items()})  # fmt: skip
        trainer = Trainer(model, trainer_settings(cfg), checkpoint_dir=fold_dir, logger=logger)
        if cfg.trainer.resume:
            trainer.resume()
        history = trainer.fit(train_set, features, test_set, description=f"fold {fold.index}")
        result = trainer.held_out_result
        if logger is not None:
            seen, picks = set(), []
            for inst in test_set:
                if inst.scene_id not in seen:
                    seen.add(inst.scene_id)
                    picks.append(inst)
            logger.denotations(model, picks[: int(cfg.logger.images)], len(history))
            logger.close()
        blob = {"model": model.state_dict(), "fold": fold.index, "held_out": list(fold.held_out),
                "test_scenes": sorted({i.scene_id for i in test_set}), "history": history,
                "config": OmegaConf.to_container(cfg, resolve=True)}  # fmt: skip
        atomic_torch_save(blob, final)
        atomic_write_text(fold_dir / "lexicon.json", model.lexicon.to_json())
        atomic_write_text(fold_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    if result is None:
        result = evaluate_instances(model, test_set, features)
    result["fold"] = fold.index
    result["held_out"] = list(fold.held_out)
    result["history"] = history
    return model, test_set, result


def _fold_job(cfg: DictConfig, index: int, out: Path, parent: int, tokens: dict[str, tuple[Token, ...]]
              ) -> dict[str, Any]:  # fmt: skip
    """One fold in a worker process (perception comes from the cache the parent filled, tokens from the
    parent); it dies with the parent and writes nothing after it is gone."""
    watch_parent(parent)
    remember_tokens(tokens)
    logging.basicConfig(level=logging.INFO, format="[%(asctime)s][%(name)s][%(levelname)s] - %(message)s")
    set_threads(cfg)
    seed_everything(int(cfg.seed))
    corpus, perceived, folds = prepare(cfg)
    return train_fold(cfg, corpus, perceived, folds[index], out)[2]


def train(cfg: DictConfig, run_dir: str | Path | None = None) -> dict[str, Any]:
    """Cross-validate the configured model; returns held-out metrics (``METRIC`` is the headline)."""
    validate_train_cfg(cfg)
    set_threads(cfg)
    seed_everything(int(cfg.seed))
    out = resolve_path(run_dir or cfg.run_dir or ".")
    with WriterLock(out):
        return _train_locked(cfg, out)


def check_run(cfg: DictConfig, run_dir: Path, folds: list[Fold]) -> None:
    """Before anything is trained or loaded: each fold folder matches ``cfg``, or is cleared with
    ``trainer.overwrite=true``."""
    for fold in folds:
        if cfg.trainer.get("overwrite", False):
            clear_fold(run_dir, fold.index)
        else:
            check_fold(run_dir / f"fold{fold.index}", cfg)


def _train_locked(cfg: DictConfig, out: Path) -> dict[str, Any]:
    corpus, perceived, folds = prepare(cfg)
    if cfg.get("fold_subset"):
        folds = [f for f in folds if f.index in set(cfg.fold_subset)]
    check_run(cfg, out, folds)
    jobs = min(int(cfg.get("n_jobs", 1)), len(folds))
    if jobs > 1:
        from joblib import Parallel, delayed

        parent = os.getpid()
        tokenize_many([e.text for e in corpus.examples])  # once here rather than in every worker
        tokens = known_tokens()
        per_fold = Parallel(n_jobs=jobs)(delayed(_fold_job)(cfg, fold.index, out, parent, tokens) for fold in folds)
    else:
        per_fold = [train_fold(cfg, corpus, perceived, fold, out)[2] for fold in folds]
    part = "development" if cfg.get("dev_folds") else "held-out"
    for result in per_fold:
        log.info("fold %d: %s accuracy %.3f (relational %.3f) on %d examples", result["fold"], part,
                 result["accuracy"], result["accuracy_relational"], result["examples"])  # fmt: skip
    n = sum(r["examples"] for r in per_fold)
    nr = sum(r["relational_examples"] for r in per_fold)
    metrics = {
        METRIC: sum(r["accuracy"] * r["examples"] for r in per_fold) / max(n, 1),
        "accuracy_relational": sum(r["accuracy_relational"] * r["relational_examples"] for r in per_fold) / max(nr, 1),
        "per_fold": [r["accuracy"] for r in per_fold],
        "per_fold_relational": [r["accuracy_relational"] for r in per_fold],
        "examples": n,
        "model": cfg.model.name,
        "split": cfg.split,
        "segmentation": cfg.segmentation.mode,
        "dev_folds": int(cfg.get("dev_folds") or 0),  # > 0: every figure is on development folds, not test folds
        "dev_splits": int(cfg.get("dev_splits") or 1),
    }
    fallbacks = sum(h.get("presupposition_relaxed", 0.0) for r in per_fold for h in r["history"][-1:])
    metrics["presupposition_relaxed_last_epoch"] = fallbacks
    if cfg.logger.enabled:
        tb = TensorBoardLogger(out / "tensorboard")
        tb.hparams(_hparams(cfg), {"hparam/accuracy": metrics[METRIC],
                                   "hparam/accuracy_relational": metrics["accuracy_relational"]})  # fmt: skip
        tb.close()
    atomic_write_json(out / "metrics.json", metrics)
    atomic_write_json(out / "predictions.json", [p for r in per_fold for p in r["predictions"]])
    log.info("%s accuracy %.3f, relational %.3f (%s)", part, metrics[METRIC], metrics["accuracy_relational"],
             json.dumps(metrics["per_fold"]))  # fmt: skip
    return metrics
