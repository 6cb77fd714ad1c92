"""Hydra glue: the ``project_root`` resolver, paths resolved outside Hydra's run folder, and builders that turn
config nodes into the library's objects (one place for each, so entry points stay thin)."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from lsp_torch.data.corpus import Corpus, load_corpus
from lsp_torch.perception.features import FeatureParams
from lsp_torch.perception.scene import Perceiver
from lsp_torch.perception.segmentation import SegmentationParams

__all__ = ["PROJECT_ROOT", "register_resolvers", "resolve_path", "corpus_from_cfg", "perceiver_from_cfg"]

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


def corpus_from_cfg(data: DictConfig) -> Corpus:
    return load_corpus(resolve_path(data.root))


def perceiver_from_cfg(cfg: DictConfig) -> Perceiver:
    seg = cfg.segmentation
    params = SegmentationParams(**OmegaConf.to_container(seg.params, resolve=True)) if "params" in seg else None
    feats = FeatureParams(**OmegaConf.to_container(cfg.features, resolve=True))  # type: ignore[arg-type]
    cache = resolve_path(cfg.paths.cache_dir) if cfg.paths.get("cache_dir") else None
    return Perceiver(mode=seg.mode, segmentation=params, features=feats, match_iou=seg.match_iou, cache_dir=cache)
