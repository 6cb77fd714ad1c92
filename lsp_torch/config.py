"""Hydra glue: the ``project_root`` resolver, paths resolved outside Hydra's run folder, and the builders entry
points share (each through ``settings.settings_from``, the one way config nodes become settings)."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from lsp_torch.data.corpus import Corpus, load_corpus
from lsp_torch.data.folds import Fold, make_folds
from lsp_torch.errors import ConfigError
from lsp_torch.perception.features import FeatureParams
from lsp_torch.perception.rgbd import DepthParams
from lsp_torch.perception.scene import Perceiver
from lsp_torch.perception.segmentation import SegmentationParams
from lsp_torch.settings import settings_from

__all__ = ["PROJECT_ROOT", "register_resolvers", "resolve_path", "data_root", "corpus_from_cfg", "gold_lexicon_path",
           "perceiver_from_cfg", "generator_settings", "validate_train_cfg"]

PROJECT_ROOT = Path(__file__).resolve().parents[1]


def register_resolvers() -> None:
    """``${project_root:}`` in configs: the repository root, wherever Hydra runs the job."""
    if not OmegaConf.has_resolver("project_root"):
        OmegaConf.register_new_resolver("project_root", lambda: str(PROJECT_ROOT))


register_resolvers()


def resolve_path(path: str | Path) -> Path:
    """An absolute path; a relative one is taken from where the command was started, not Hydra's run folder."""
    p = Path(path).expanduser()
    if p.is_absolute():
        return p
    try:
        from hydra.utils import get_original_cwd

        return (Path(get_original_cwd()) / p).resolve()
    except (ImportError, ValueError):
        return p.resolve()


def generator_settings(data: DictConfig):  # type: ignore[no-untyped-def]  # -> GeneratorSettings
    from lsp_torch.synthetic.corpus import GeneratorSettings

    return GeneratorSettings.from_dict(OmegaConf.to_container(data.generator, resolve=True))  # type: ignore[arg-type]


def data_root(cfg: DictConfig) -> Path:
    """The corpus folder: ``data.root``, or for a generated corpus (``data.generator``) its folder in the
    cache, generated on first use."""
    data = cfg.data
    if data.get("root"):
        return resolve_path(data.root)
    if data.get("generator") is None:
        raise ValueError(f"data={data.get('name')}: set data.root (a corpus folder) or data.generator")
    from lsp_torch.synthetic.corpus import ensure_corpus

    workers = int(data.generator.get("workers", 2))
    return ensure_corpus(generator_settings(data), resolve_path(cfg.paths.cache_dir), workers)


def corpus_from_cfg(cfg: DictConfig) -> Corpus:
    """The corpus of ``cfg.data``: a folder in the corpus layout, or an interaction log (``format: interactions``)."""
    if cfg.data.get("format") == "interactions":
        from lsp_torch.data.interactions import load_interactions

        return load_interactions(data_root(cfg))
    return load_corpus(data_root(cfg))


def folds_from_cfg(corpus: Corpus, cfg: DictConfig) -> list[Fold]:
    """The folds a run trains and reports: ``split``, ``folds``, ``seed``, and its development folds
    (``dev_folds``, ``dev_splits``; runs saved before ``dev_splits`` existed held out one inner split)."""
    return make_folds(corpus, cfg.split, int(cfg.folds), int(cfg.seed), int(cfg.get("dev_folds") or 0),
                      int(cfg.get("dev_splits") or 1))


def gold_lexicon_path(cfg: DictConfig) -> Path:
    """``data.gold_lexicon``, or the ``gold_lexicon.json`` a generated corpus carries."""
    if cfg.data.get("gold_lexicon"):
        return resolve_path(cfg.data.gold_lexicon)
    return data_root(cfg) / "gold_lexicon.json"


def perceiver_from_cfg(cfg: DictConfig) -> Perceiver:
    seg = cfg.segmentation
    params = settings_from(SegmentationParams, seg.params) if "params" in seg else None
    feats = settings_from(FeatureParams, cfg.features)
    depth = settings_from(DepthParams, seg.depth) if "depth" in seg else None
    cache = resolve_path(cfg.paths.cache_dir) if cfg.paths.get("cache_dir") else None
    return Perceiver(mode=seg.mode, segmentation=params, features=feats, match_iou=seg.match_iou, cache_dir=cache,
                     depth=depth)  # fmt: skip


_ABSENT = object()
_KIND_NAMES = {int: "an integer", float: "a number", str: "a string"}


def _checked(cfg: DictConfig, key: str, kind: type, low: float | None = None, choices: tuple | None = None,
             strict_low: bool = False) -> None:  # fmt: skip
    """Raise ``ConfigError`` unless ``cfg``'s ``key`` (when present) is of ``kind``, in range and among ``choices``."""
    value = OmegaConf.select(cfg, key, default=_ABSENT)
    if value is _ABSENT:
        return
    kinds = (int, float) if kind is float else (kind,)
    ok = isinstance(value, kinds) and not isinstance(value, bool)
    if ok and low is not None:
        ok = value > low if strict_low else value >= low
    if ok and choices is not None:
        ok = value in choices
    if not ok:
        if choices is not None:
            want = f"one of {', '.join(map(str, choices))}"
        else:
            want = _KIND_NAMES[kind] + ("" if low is None else f" {'>' if strict_low else '>='} {low:g}")
        raise ConfigError(f"{key}={value!r}: must be {want}")


def validate_train_cfg(cfg: DictConfig) -> None:
    """Refuse values no run can use (``trainer.epochs=-1``, ``folds=1``, ``trainer.lr=abc``) before anything
    loads; ``folds`` against the corpus's groups is checked when the folds are made."""
    from lsp_torch.data.folds import SPLITS
    from lsp_torch.inference.solve import SOLVERS

    _checked(cfg, "seed", int, 0)
    _checked(cfg, "folds", int, 2)
    _checked(cfg, "n_jobs", int, 1)
    _checked(cfg, "torch_threads", int, 1)
    _checked(cfg, "split", str, choices=SPLITS)
    _checked(cfg, "solver.name", str, choices=tuple(sorted(SOLVERS)))
    for key in ("trainer.epochs", "trainer.batch_size", "trainer.reparse_every", "parser.beam", "model.k_train",
                "model.k_test"):  # fmt: skip
        _checked(cfg, key, int, 1)
    for key in ("trainer.eval_every", "trainer.eval_train_limit"):
        _checked(cfg, key, int, 0)
    _checked(cfg, "trainer.lr", float, 0, strict_low=True)
    _checked(cfg, "trainer.l2", float, 0)
    if OmegaConf.select(cfg, "trainer.l2_relations") is not None:
        _checked(cfg, "trainer.l2_relations", float, 0)
    _checked(cfg, "trainer.optimizer", str, choices=("sgd", "adagrad", "adam"))
    subset = cfg.get("fold_subset")
    if subset is not None:
        folds = int(cfg.folds) * (int(cfg.get("dev_splits") or 1) if cfg.get("dev_folds") else 1)
        if not all(isinstance(i, int) and 0 <= i < folds for i in subset):
            raise ConfigError(f"fold_subset={list(subset)}: must list fold indices between 0 and {folds - 1}")
