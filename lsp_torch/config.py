"""Hydra glue: the ``project_root`` resolver, paths resolved outside Hydra's run folder, and builders that turn
config nodes into the library's objects (one place for each, so entry points stay thin)."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from lsp_torch.data.corpus import Corpus, load_corpus
from lsp_torch.perception.features import FeatureParams
from lsp_torch.perception.rgbd import DepthParams
from lsp_torch.perception.scene import Perceiver
from lsp_torch.perception.segmentation import SegmentationParams

__all__ = ["PROJECT_ROOT", "register_resolvers", "resolve_path", "data_root", "corpus_from_cfg", "gold_lexicon_path",
           "perceiver_from_cfg", "generator_settings"]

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


def gold_lexicon_path(cfg: DictConfig) -> Path:
    """``data.gold_lexicon``, or the ``gold_lexicon.json`` a generated corpus carries."""
    if cfg.data.get("gold_lexicon"):
        return resolve_path(cfg.data.gold_lexicon)
    return data_root(cfg) / "gold_lexicon.json"


def perceiver_from_cfg(cfg: DictConfig) -> Perceiver:
    seg = cfg.segmentation
    params = SegmentationParams(**OmegaConf.to_container(seg.params, resolve=True)) if "params" in seg else None
    feats = FeatureParams(**OmegaConf.to_container(cfg.features, resolve=True))  # type: ignore[arg-type]
    depth = DepthParams(**OmegaConf.to_container(seg.depth, resolve=True)) if "depth" in seg else None  # type: ignore[arg-type]
    cache = resolve_path(cfg.paths.cache_dir) if cfg.paths.get("cache_dir") else None
    return Perceiver(mode=seg.mode, segmentation=params, features=feats, match_iou=seg.match_iou, cache_dir=cache,
                     depth=depth)  # fmt: skip
