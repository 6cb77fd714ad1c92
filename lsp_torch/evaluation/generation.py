"""Table III of the seed paper, judged automatically: ``python evaluate.py task=generation``.

For each held-out fold and model (LSP+det, LSP), every held-out scene's target is described by that fold's
model with its fold's LM and vocabulary (the description is the same for every person who described that
scene, so it is generated once and weighted by their number). Rows: the models, the relational Incremental
Algorithm on the annotation (oracle perception) and the human descriptions themselves, all judged by
``judge``. Dice compares each description's attribute set with the patterns people wrote for that scene.
``task.objects=all`` describes every annotated object of the held-out scenes once instead (the targets alone
are few, and both models can sit at the ceiling on them); Dice then covers the targets only, and the human row
stays the targets' descriptions.
"""

from __future__ import annotations

import logging
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from lsp_torch.config import gold_lexicon_path, resolve_path
from lsp_torch.data.corpus import Corpus, Scene
from lsp_torch.evaluation.gold import GoldLexicon
from lsp_torch.evaluation.judge import Judgement, aggregate, dice, judge
from lsp_torch.experiment import fold_model_path, load_fold_model, prepare, train
from lsp_torch.generation.incremental import describe_annotated
from lsp_torch.generation.search import GenerationSettings, fit_generator
from lsp_torch.learning.data import make_instances

__all__ = ["generation_task", "generation_settings", "scene_patterns"]

log = logging.getLogger(__name__)
VARIANTS = ("lsp_det", "lsp")


def generation_settings(cfg: DictConfig) -> GenerationSettings:
    g = cfg.generation
    return GenerationSettings(
        mode=g.mode, depth=int(g.depth), max_adjectives=int(g.max_adjectives),
        phrases_per_segment=int(g.phrases_per_segment), target_articles=tuple(g.target_articles),
        landmark_articles=tuple(g.landmark_articles), max_checks=int(g.max_checks),
        max_phrase_checks=int(g.max_phrase_checks), lm_interpolation=float(g.lm_interpolation),
        min_count=int(g.min_count), min_relation_count=int(g.min_relation_count), prefilter=bool(g.prefilter),
        lsp_weight=float(g.lsp_weight), relation_weight=float(g.relation_weight), solver=str(g.solver),
    )  # fmt: skip


def scene_patterns(corpus: Corpus) -> dict[str, list[set[str]]]:
    """The attribute patterns people wrote, per scene."""
    out: dict[str, list[set[str]]] = defaultdict(list)
    for ex in corpus.examples:
        if ex.pattern:
            out[ex.scene_id].append(set(ex.pattern.split()))
    return out


def _mean_dice(attrs: set[str], patterns: list[set[str]]) -> float:
    return sum(dice(attrs, p) for p in patterns) / len(patterns) if patterns else 0.0


def _dice_of(j: Judgement, scene: Scene, obj: str, patterns: dict[str, list[set[str]]]) -> float | None:
    """Dice against what people wrote of the scene's target (None for the objects nobody described)."""
    return _mean_dice(j.attributes, patterns[scene.id]) if obj == scene.target else None


def _verdict(j: Judgement) -> dict[str, Any]:
    return {"relation_correct": j.relation_correct, "unique": j.unique, "nouns": f"{j.nouns_correct}/{j.nouns}",
            "adjectives": f"{j.adjectives_correct}/{j.adjectives}"}  # fmt: skip


def _objects(scene: Scene, examples: int, every_object: bool) -> list[tuple[str, int]]:
    """(object, weight) to describe in a held-out scene: its target, weighted by the descriptions people wrote of
    it (Table III), or (``task.objects=all``) every annotated object once."""
    if every_object:
        return [(o.id, 1) for o in scene.objects]
    return [(scene.target, examples)] if scene.target else []


def generation_task(cfg: DictConfig) -> dict[str, Any]:
    from lsp_torch.evaluation.denotation import _variant_cfg

    run_dir = resolve_path(cfg.run_dir) if cfg.get("run_dir") else resolve_path(cfg.paths.output_dir) / "denotation"
    variants = list(cfg.task.get("variants", VARIANTS))
    corpus, perceived, folds = prepare(cfg)
    gold = GoldLexicon.load(gold_lexicon_path(cfg))
    settings = generation_settings(cfg)
    patterns = scene_patterns(corpus)
    objects = str(cfg.task.get("objects", "targets"))
    if objects not in ("targets", "all"):
        raise ValueError(f"task.objects must be targets or all, got {objects!r}")
    every_object = objects == "all"
    for v in variants:
        vdir = Path(run_dir) / v
        if not all(fold_model_path(vdir, f.index).is_file() for f in folds):
            log.info("training %s into %s", v, vdir)
            train(_variant_cfg(cfg, v), vdir)
    rows: dict[str, list[tuple[Judgement, float, float | None]]] = {v: [] for v in [*variants, "incremental", "human"]}
    descriptions: list[dict[str, Any]] = []
    seconds: list[float] = []
    no_segment = 0
    for fold in folds:
        by_scene: dict[str, int] = defaultdict(int)
        for i in fold.test:
            by_scene[corpus.examples[i].scene_id] += 1
            ex = corpus.examples[i]
            hj = judge(ex.text, corpus.scenes[ex.scene_id], ex.target, gold)
            rows["human"].append((hj, 1.0, _mean_dice(hj.attributes, patterns[ex.scene_id])))
        train_tokens = [inst.tokens for inst in make_instances(corpus, fold.train, perceived, merge=False)]
        held_out = {inst.scene_id for inst in make_instances(corpus, fold.test, perceived)}
        for v in variants:
            model, _ = load_fold_model(Path(run_dir) / v, fold.index, cfg.solver.name, held_out)
            gen = fit_generator(model, train_tokens, settings)
            for sid, n in sorted(by_scene.items()):
                scene, p = corpus.scenes[sid], perceived[sid]
                if not scene.target and not every_object:
                    no_segment += n
                for obj, weight in _objects(scene, n, every_object):
                    seg = p.segment_of(obj)
                    if seg is None:
                        no_segment += weight
                        continue
                    t0 = time.perf_counter()
                    d = gen.describe(p.features, seg)
                    seconds.append(time.perf_counter() - t0)
                    text = d.text if d is not None else ""
                    j = judge(text, scene, obj, gold)
                    rows[v].append((j, weight, _dice_of(j, scene, obj, patterns)))
                    descriptions.append({"scene": sid, "target": obj, "model": v, "fold": fold.index, "text": text,
                                         "examples": weight, "lsp_unique": bool(d and d.unique),
                                         "judged": _verdict(j)})  # fmt: skip
        for sid, n in sorted(by_scene.items()):
            scene = corpus.scenes[sid]
            for obj, weight in _objects(scene, n, every_object):
                ia = describe_annotated(scene, obj).text
                j = judge(ia, scene, obj, gold)
                rows["incremental"].append((j, weight, _dice_of(j, scene, obj, patterns)))
                descriptions.append({"scene": sid, "target": obj, "model": "incremental", "fold": fold.index,
                                     "text": ia, "examples": weight})  # fmt: skip
    seconds.sort()
    return {
        "table3": {k: aggregate(v) for k, v in rows.items()},
        "examples": sum(len(f.test) for f in folds),
        "objects": objects,
        "examples_without_target_segment": no_segment // max(len(variants), 1),
        "median_seconds_per_target": seconds[len(seconds) // 2] if seconds else 0.0,
        "split": cfg.split,
        "segmentation": cfg.segmentation.mode,
        "descriptions": descriptions,
        "run_dir": str(run_dir),
        "config": OmegaConf.to_container(cfg.generation, resolve=True),
    }
