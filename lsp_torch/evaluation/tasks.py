"""The tasks of ``evaluate.py``, each a plain function ``cfg -> report`` (testable without Hydra's CLI)."""

from __future__ import annotations

from collections.abc import Callable

from omegaconf import DictConfig, OmegaConf

from lsp_torch.config import corpus_from_cfg, gold_lexicon_path, perceiver_from_cfg
from lsp_torch.data.gold import GoldLexicon
from lsp_torch.errors import ConfigError
from lsp_torch.evaluation.oracle import oracle_check
from lsp_torch.evaluation.perception_report import perception_report
from lsp_torch.evaluation.seeds import over_seeds
from lsp_torch.experiment import set_threads

__all__ = ["TASKS", "run_task"]


def perception_task(cfg: DictConfig) -> dict:
    corpus = corpus_from_cfg(cfg)
    report = perception_report(corpus, perceiver_from_cfg(cfg)).as_report()
    report["corpus"] = {"name": corpus.name, "examples": len(corpus), "skipped_rows": len(corpus.skipped)}
    report["segmentation_mode"] = cfg.segmentation.mode
    return report


def oracle_task(cfg: DictConfig) -> dict:
    corpus = corpus_from_cfg(cfg)
    gold = GoldLexicon.load(gold_lexicon_path(cfg))
    result = oracle_check(
        corpus,
        gold,
        k=cfg.task.k,
        beam=cfg.parser.beam,
        weights=OmegaConf.to_container(cfg.parser.init_weights),  # type: ignore[arg-type]
        rules=tuple(cfg.parser.rules),
        prune=cfg.task.prune,
        min_tag_share=cfg.parser.min_tag_share,
        noun_categories=tuple(cfg.parser.noun_categories),
        locations=bool(cfg.parser.locations),
    )
    report = result.as_report()
    report["corpus"] = {"name": corpus.name, "examples": len(corpus), "skipped_rows": len(corpus.skipped)}
    return report


def denotation_task(cfg: DictConfig) -> dict:
    from lsp_torch.evaluation.denotation import denotation_task as run

    return run(cfg)


def generation_task(cfg: DictConfig) -> dict:
    from lsp_torch.evaluation.generation import generation_task as run

    return run(cfg)


TASKS: dict[str, Callable[[DictConfig], dict]] = {
    "perception": perception_task,
    "oracle": oracle_task,
    "denotation": denotation_task,
    "all_objects": denotation_task,  # task.tables=false: the all-objects part of the denotation task
    "generation": generation_task,
}


def run_task(cfg: DictConfig) -> dict:
    """The configured task's report; with ``seeds=[...]``, one per seed and their mean and sd."""
    name = cfg.task.name
    if name not in TASKS:
        raise ConfigError(f"task={name!r}: unknown; known: {', '.join(sorted(TASKS))}")
    set_threads(cfg)
    if cfg.get("seeds"):
        return over_seeds(cfg, TASKS[name])
    return TASKS[name](cfg)
