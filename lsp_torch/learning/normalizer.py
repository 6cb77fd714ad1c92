"""Feature normalisation fitted on training scenes: each dimension standardised, then each category block
scaled by ``d ** -power`` (``d`` its width): power 0.5 gives the block unit total variance, so a 324-d HOG does
not drown the colour histogram (DESIGN.md: standardising HOG next to a colour histogram dropped colour accuracy
from 1.00 to 0.57); power 0 leaves each dimension at unit variance, which keeps one colour bin cheap to use
under an L2 penalty. The powers per block are settings (``conf/features``)."""

from __future__ import annotations

from collections.abc import Iterable

import torch

from lsp_torch.perception.features import SceneFeatures

__all__ = ["FeatureNormalizer"]


class FeatureNormalizer:
    """``(x − mean) / std · block_scale`` for category and relation features."""

    def __init__(self, cat_mean, cat_scale, rel_mean, rel_scale) -> None:  # type: ignore[no-untyped-def]
        self.cat_mean, self.cat_scale = cat_mean, cat_scale
        self.rel_mean, self.rel_scale = rel_mean, rel_scale

    @classmethod
    def fit(
        cls, scenes: Iterable[SceneFeatures], block_power: dict[str, float] | None = None, eps: float = 1e-6
    ) -> FeatureNormalizer:
        scenes = list(scenes)
        if not scenes:
            raise ValueError("cannot fit feature normalisation on no scenes")
        cat = torch.cat([s.cat for s in scenes])
        rel = torch.cat([s.rel[~torch.eye(s.num_segments, dtype=torch.bool)] for s in scenes])
        cat_mean, cat_std = cat.mean(0), cat.std(0).clamp_min(eps)
        scale = 1.0 / cat_std
        blocks = scenes[0].cat_blocks
        missing = sorted(set(blocks) - set(block_power or {}))
        if block_power is not None and missing:
            raise ValueError(f"model.block_power gives no power for the feature blocks {missing}")
        for name, block in blocks.items():  # without powers each block has unit total variance
            scale[block] /= (block.stop - block.start) ** (0.5 if block_power is None else float(block_power[name]))
        live = cat.std(0) > eps  # constant dimensions carry nothing
        scale = torch.where(live, scale, torch.zeros_like(scale))
        if rel.shape[0] < 2:  # scenes of one segment: no pairs to scale by, so relation features carry nothing
            width = scenes[0].rel.shape[2]
            return cls(cat_mean, scale, torch.zeros(width), torch.zeros(width))
        rel_mean, rel_std = rel.mean(0), rel.std(0).clamp_min(eps)
        rel_scale = torch.where(rel.std(0) > eps, 1.0 / rel_std, torch.zeros_like(rel_std))
        return cls(cat_mean, scale, rel_mean, rel_scale)

    def __call__(self, f: SceneFeatures) -> tuple[torch.Tensor, torch.Tensor]:
        """Normalised ``[E, D_cat]`` and ``[E, E, D_rel]`` features."""
        if f.cat.shape[1] != self.cat_mean.shape[0] or f.rel.shape[-1] != self.rel_mean.shape[0]:
            raise ValueError(
                f"features of {f.cat.shape[1]} category / {f.rel.shape[-1]} relation dimensions, but the model was "
                f"fitted on {self.cat_mean.shape[0]} / {self.rel_mean.shape[0]}: it comes from an older feature "
                "layout; train it again (trainer.overwrite=true)"
            )
        return (f.cat - self.cat_mean) * self.cat_scale, (f.rel - self.rel_mean) * self.rel_scale

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {"cat_mean": self.cat_mean, "cat_scale": self.cat_scale, "rel_mean": self.rel_mean,
                "rel_scale": self.rel_scale}  # fmt: skip

    @classmethod
    def from_state_dict(cls, d: dict[str, torch.Tensor]) -> FeatureNormalizer:
        return cls(d["cat_mean"], d["cat_scale"], d["rel_mean"], d["rel_scale"])
