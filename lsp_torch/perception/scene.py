"""A perceived scene: segments, features, the pointed-at segment and the segments matched to the annotation.

This is the one entry point from a corpus scene to tensors; results are cached per image file content and
settings under the project's ``.cache/`` so that repeated runs and sweeps do not segment again.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
import torch

from lsp_torch.data.corpus import CorpusError, Scene
from lsp_torch.io import atomic_torch_save
from lsp_torch.perception.boxes import box_containing, match_boxes
from lsp_torch.perception.features import FeatureParams, SceneFeatures, scene_features
from lsp_torch.perception.segmentation import Segment, SegmentationParams, oracle_segments, segment_rgb

__all__ = ["PerceivedScene", "Perceiver", "read_image", "SEGMENTATION_MODES"]

SEGMENTATION_MODES = ("auto", "oracle")
CACHE_VERSION = 2


@dataclass
class PerceivedScene:
    """What perception makes of one scene."""

    scene_id: str
    segments: list[Segment]
    features: SceneFeatures
    pointed: int | None  # segment indicated by the pointing gesture (arrow tip), the training denotation
    object_segment: dict[str, int]  # annotated object id -> matched segment (IoU >= threshold)

    @property
    def num_segments(self) -> int:
        return len(self.segments)

    def segment_of(self, object_id: str) -> int | None:
        return self.object_segment.get(object_id)


def read_image(path: Path) -> np.ndarray:
    """An 8-bit BGR image; an error naming the file if it is missing or unreadable."""
    if not path.is_file():
        raise CorpusError(f"{path}: image is missing")
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise CorpusError(f"{path}: image cannot be read")
    return img


def _pack(seg: Segment) -> dict:
    mask = None if seg.mask is None else (seg.mask.shape, np.packbits(seg.mask))
    return {"box": seg.box, "mask": mask, "source": seg.source}


def _unpack(blob: dict) -> Segment:
    mask = None
    if blob["mask"] is not None:
        shape, bits = blob["mask"]
        mask = np.unpackbits(bits, count=int(np.prod(shape))).reshape(shape).astype(bool)
    return Segment(box=tuple(blob["box"]), mask=mask, source=blob["source"])


class Perceiver:
    """Segments scenes and computes their features, with a per-image cache."""

    def __init__(
        self,
        mode: str = "auto",
        segmentation: SegmentationParams | None = None,
        features: FeatureParams | None = None,
        match_iou: float = 0.5,
        cache_dir: str | Path | None = None,
    ) -> None:
        if mode not in SEGMENTATION_MODES:
            raise ValueError(f"segmentation mode must be one of {SEGMENTATION_MODES}, got {mode!r}")
        self.mode = mode
        self.segmentation = segmentation or SegmentationParams()
        self.features = features or FeatureParams()
        self.match_iou = match_iou
        self.cache_dir = Path(cache_dir) if cache_dir is not None else None
        self._memory: dict[str, PerceivedScene] = {}

    def _key(self, scene: Scene) -> str:
        h = hashlib.sha1(scene.clean_image.read_bytes())
        settings = {
            "v": CACHE_VERSION,
            "mode": self.mode,
            "seg": asdict(self.segmentation),
            "feat": asdict(self.features),
            "oracle": [o.bbox for o in scene.objects] if self.mode == "oracle" else None,
        }
        h.update(json.dumps(settings, sort_keys=True).encode())
        return h.hexdigest()[:20]

    def __call__(self, scene: Scene) -> PerceivedScene:
        if not scene.clean_image.is_file():
            raise CorpusError(f"{scene.clean_image}: image of scene {scene.id} is missing")
        key = self._key(scene)
        if key in self._memory:
            return self._memory[key]
        path = self.cache_dir / "perception" / f"{key}.pt" if self.cache_dir else None
        segments: list[Segment]
        feats: SceneFeatures
        if path is not None and path.is_file():
            blob = torch.load(path, weights_only=False)
            segments, feats = [_unpack(s) for s in blob["segments"]], blob["features"]
        else:
            image = read_image(scene.clean_image)
            if self.mode == "oracle":
                segments = oracle_segments(scene, image, self.segmentation, self.match_iou)
            else:
                segments = segment_rgb(image, self.segmentation)
            feats = scene_features(image, segments, self.features)
            if path is not None:
                atomic_torch_save({"segments": [_pack(s) for s in segments], "features": feats}, path)
        boxes = [s.box for s in segments]
        matched = match_boxes([o.bbox for o in scene.objects], boxes, self.match_iou)
        object_segment = {scene.objects[i].id: j for i, j in matched.items()}
        pointed = box_containing(scene.arrow_tip, boxes) if scene.arrow_tip is not None else None
        result = PerceivedScene(scene.id, segments, feats, pointed, object_segment)
        self._memory[key] = result
        return result
