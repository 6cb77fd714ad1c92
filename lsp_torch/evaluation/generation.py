"""Table III of the seed paper, judged automatically: ``python evaluate.py task=generation``.

For each held-out fold and model (LSP+det, LSP), every object the held-out descriptions are about (GRE3D3: each
scene's target; a corpus with a target per description: each of them) is described by that fold's model with
its fold's LM and vocabulary, once, weighted by the number of descriptions of it. Rows: the models, the
relational Incremental Algorithm on the annotation (oracle perception) and the human descriptions themselves,
all judged by ``judge``. Dice compares each description's attribute set with the patterns people wrote for
that object. ``task.objects=all`` describes every annotated object of the held-out scenes once instead (the
targets alone are few, and both models can sit at the ceiling on them); Dice then covers the described objects
only, and the human row stays the people's descriptions.
"""

from __future__ import annotations

import logging
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import replace
from itertools import product
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from lsp_torch.config import gold_lexicon_path, resolve_path
from lsp_torch.data.corpus import Corpus
from lsp_torch.data.gold import GoldLexicon
from lsp_torch.errors import ConfigError
from lsp_torch.evaluation.judge import Judgement, aggregate, dice, judge, miss
from lsp_torch.experiment import load_fold_model, prepare
from lsp_torch.generation.incremental import describe_annotated
from lsp_torch.generation.search import GenerationSettings, Generator, fit_generator
from lsp_torch.learning.data import make_instances
from lsp_torch.settings import settings_from

__all__ = ["generation_task", "generation_settings", "target_patterns"]

log = logging.getLogger(__name__)
VARIANTS = ("lsp_det", "lsp")


def generation_settings(cfg: DictConfig) -> GenerationSettings:
    return settings_from(GenerationSettings, cfg.generation)


def target_patterns(corpus: Corpus) -> dict[tuple[str, str], list[set[str]]]:
    """The attribute patterns people wrote, per (scene, target) described."""
    out: dict[tuple[str, str], list[set[str]]] = defaultdict(list)
    for ex in corpus.examples:
        if ex.pattern and ex.target:
            out[(ex.scene_id, ex.target)].append(set(ex.pattern.split()))
    return out


def _mean_dice(attrs: set[str], patterns: list[set[str]]) -> float:
    return sum(dice(attrs, p) for p in patterns) / len(patterns) if patterns else 0.0


def _dice(j: Judgement, patterns: list[set[str]] | None) -> float | None:
    """Dice against what people wrote of this object (None for objects nobody described)."""
    return _mean_dice(j.attributes, patterns) if patterns else None


def _verdict(j: Judgement) -> dict[str, Any]:
    return {"relation_correct": j.relation_correct, "unique": j.unique, "nouns": f"{j.nouns_correct}/{j.nouns}",
            "adjectives": f"{j.adjectives_correct}/{j.adjectives}"}  # fmt: skip


def _objects(corpus: Corpus, test: Sequence[int], every_object: bool) -> tuple[list[tuple[str, str, int]], int]:
    """(scene, object, weight) to describe for a fold's held-out examples, and how many examples name no target.

    Table III: each object people described, weighted by their descriptions of it (GRE3D3 has one target per
    scene, other corpora one per description); ``task.objects=all``: every annotated object of the held-out
    scenes once."""
    counts: dict[tuple[str, str], int] = defaultdict(int)
    untargeted = 0
    for i in test:
        ex = corpus.examples[i]
        if ex.target:
            counts[(ex.scene_id, ex.target)] += 1
        else:
            untargeted += 1
    if every_object:
        scenes = sorted({corpus.examples[i].scene_id for i in test})
        return [(sid, o.id, 1) for sid in scenes for o in corpus.scenes[sid].objects], untargeted
    return [(sid, obj, n) for (sid, obj), n in sorted(counts.items())], untargeted


def _tune(gen: Generator, targets: list[tuple[str, str, int]], corpus: Corpus, perceived: dict, gold: GoldLexicon,
          grid: DictConfig, description: str = "", progress: bool = False) -> dict[str, Any]:  # fmt: skip
    """Set ``gen``'s ranking weights to the grid point with the best Table III unique (then relations) on
    ``targets`` (a fold's training scenes: never the scenes the fold reports on); returns the choice."""
    base, best = gen.settings, None
    targets = sorted(targets, key=lambda t: (-t[2], t[0], t[1]))[: int(grid.max_targets)]
    points = list(product(grid.lsp_weight, grid.relation_weight))
    for lw, rw in tqdm(points, desc=f"{description} ranking weights", disable=not progress, leave=False):
        gen.settings = replace(base, lsp_weight=float(lw), relation_weight=float(rw))
        rows = []
        for sid, obj, weight in targets:
            seg = perceived[sid].segment_of(obj)
            d = gen.describe(perceived[sid].features, seg) if seg is not None else None
            rows.append((judge(d.text, corpus.scenes[sid], obj, gold) if d else miss(), weight, None))
        row = aggregate(rows)
        key = (row["unique"], row["relations"])
        if best is None or key > best[0]:
            best = (key, gen.settings)
    gen.settings = best[1]  # type: ignore[index]
    return {"lsp_weight": gen.settings.lsp_weight, "relation_weight": gen.settings.relation_weight,
            "unique_on_training_scenes": best[0][0], "targets": len(targets)}  # type: ignore[index]  # fmt: skip


def _generate(gen: Generator, model: str, fold: int, todo: list[tuple[str, str, int]], corpus: Corpus,
              perceived: dict, gold: GoldLexicon, patterns: dict[tuple[str, str], list[set[str]]],
              ) -> tuple[list[tuple[Judgement, float, float | None]], list[dict[str, Any]], list[float]]:  # fmt: skip
    """One model's description of each ``(scene, object, weight)`` in ``todo`` (the targets people and the
    Incremental Algorithm are judged on), judged: rows for Table III, the listed descriptions, and the seconds
    each took. An object without a segment is a miss."""
    rows, listed, seconds = [], [], []
    for sid, obj, weight in todo:
        scene, p = corpus.scenes[sid], perceived[sid]
        seg = p.segment_of(obj)
        d = None
        if seg is not None:
            t0 = time.perf_counter()
            d = gen.describe(p.features, seg)
            seconds.append(time.perf_counter() - t0)
        text = d.text if d is not None else ""
        j = judge(text, scene, obj, gold) if text else miss()
        dice_ = _dice(j, patterns.get((sid, obj)))
        rows.append((j, weight, (dice_ and 0.0) if not text else dice_))  # a miss shares nothing
        listed.append({"scene": sid, "target": obj, "model": model, "fold": fold, "text": text, "examples": weight,
                       "lsp_unique": bool(d and d.unique), "judged": _verdict(j)})  # fmt: skip
    return rows, listed, seconds


def _incremental(fold: int, todo: list[tuple[str, str, int]], corpus: Corpus, gold: GoldLexicon,
                 patterns: dict[tuple[str, str], list[set[str]]],
                 ) -> tuple[list[tuple[Judgement, float, float | None]], list[dict[str, Any]]]:  # fmt: skip
    """The Incremental Algorithm's description of each object in ``todo`` from the annotation, judged."""
    rows, listed = [], []
    for sid, obj, weight in todo:
        scene = corpus.scenes[sid]
        ia = describe_annotated(scene, obj).text
        j = judge(ia, scene, obj, gold)
        rows.append((j, weight, _dice(j, patterns.get((sid, obj)))))
        listed.append({"scene": sid, "target": obj, "model": "incremental", "fold": fold, "text": ia,
                       "examples": weight})  # fmt: skip
    return rows, listed


def generation_task(cfg: DictConfig) -> dict[str, Any]:
    """Table III: each model's description of each held-out target (``task.objects=all``: every annotated
    object), judged beside people's and the Incremental Algorithm's."""
    from lsp_torch.evaluation.denotation import ensure_variants

    run_dir = resolve_path(cfg.run_dir) if cfg.get("run_dir") else resolve_path(cfg.paths.output_dir) / "denotation"
    variants = list(cfg.task.get("variants", VARIANTS))
    corpus, perceived, folds = prepare(cfg)
    gold = GoldLexicon.load(gold_lexicon_path(cfg))
    settings = generation_settings(cfg)
    patterns = target_patterns(corpus)
    objects = str(cfg.task.get("objects", "targets"))
    if objects not in ("targets", "all"):
        raise ConfigError(f"task.objects={objects!r}: must be targets or all")
    every_object = objects == "all"
    dirs = ensure_variants(cfg, Path(run_dir), variants, folds)
    rows: dict[str, list[tuple[Judgement, float, float | None]]] = {v: [] for v in [*variants, "incremental", "human"]}
    descriptions: list[dict[str, Any]] = []
    seconds: list[float] = []
    no_segment = 0
    tune = cfg.task.get("tune")  # ranking weights chosen per fold on its training scenes
    tuned: dict[str, list[dict[str, Any]]] = {}
    for fold in folds:
        for i in fold.test:
            ex = corpus.examples[i]
            if ex.target:
                hj = judge(ex.text, corpus.scenes[ex.scene_id], ex.target, gold)
                rows["human"].append((hj, 1, _mean_dice(hj.attributes, patterns[(ex.scene_id, ex.target)])))
        todo, untargeted = _objects(corpus, fold.test, every_object)
        no_segment += untargeted + sum(w for sid, obj, w in todo if perceived[sid].segment_of(obj) is None)
        train_tokens = [inst.tokens for inst in make_instances(corpus, fold.train, perceived, merge=False)]
        held_out = {inst.scene_id for inst in make_instances(corpus, fold.test, perceived)}
        for v in variants:
            t0 = time.perf_counter()
            model, _ = load_fold_model(dirs[v], fold.index, cfg.solver.name, held_out)
            gen = fit_generator(model, train_tokens, settings)
            if tune is not None:
                train_targets, _ = _objects(corpus, fold.train, False)
                choice = _tune(gen, train_targets, corpus, perceived, gold, tune, f"fold {fold.index} {v}",
                               bool(cfg.trainer.get("progress", False)))
                tuned.setdefault(v, []).append({"fold": fold.index, **choice})
                log.info("fold %d %s: ranking weights %s / %s chosen on %d training targets (%.0f s)", fold.index,
                         v, gen.settings.lsp_weight, gen.settings.relation_weight, tuned[v][-1]["targets"],
                         time.perf_counter() - t0)  # fmt: skip
            judged, listed, took = _generate(gen, v, fold.index, todo, corpus, perceived, gold, patterns)
            log.info("fold %d %s: %d held-out objects described (%.0f s); fold %d of %d", fold.index, v, len(todo),
                     sum(took), fold.index + 1, len(folds))  # fmt: skip
            rows[v] += judged
            descriptions += listed
            seconds += took
        judged, listed = _incremental(fold.index, todo, corpus, gold, patterns)
        rows["incremental"] += judged
        descriptions += listed
    seconds.sort()
    return {
        "table3": {k: aggregate(v) for k, v in rows.items()},
        "examples": sum(len(f.test) for f in folds),
        "objects": objects,
        "examples_without_target_segment": no_segment,
        "median_seconds_per_target": seconds[len(seconds) // 2] if seconds else 0.0,
        "split": cfg.split,
        "segmentation": cfg.segmentation.mode,
        "tuned": tuned or None,
        "descriptions": descriptions,
        "run_dir": str(run_dir),
        "config": OmegaConf.to_container(cfg.generation, resolve=True),
    }
