"""A perceived scene: segments, features, the pointed-at segment and the segments matched to the annotation.

This is the one entry point from a corpus scene to tensors; results are cached per image file content and
settings under the project's ``.cache/`` so that repeated runs and sweeps do not segment again. A scene with a
depth image (and its camera) is segmented in RGB-D (``rgbd.py``) and pointed at by skeleton tracks
(``pointing.py``); one without, in RGB, pointed at by the arrow tip.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
import torch

from lsp_torch.data.corpus import CorpusError, Scene, Track
from lsp_torch.io import atomic_torch_save
from lsp_torch.perception.boxes import box_containing, match_boxes
from lsp_torch.perception.features import FeatureParams, SceneFeatures, scene_features
from lsp_torch.perception.pointing import MIN_FRAMES, PointingTrace, pointing_trace
from lsp_torch.perception.rgbd import DepthParams, TableFrame, segment_rgbd
from lsp_torch.perception.segmentation import Segment, SegmentationParams, oracle_segments, segment_rgb

__all__ = ["PerceivedScene", "Perceiver", "read_image", "SEGMENTATION_MODES"]

SEGMENTATION_MODES = ("auto", "oracle")
#: Feature settings added after caches were written, at the value that computes what was computed before them.
FEATURES_ADDED = {"mask_relations": False, "mask_contact_px": 3, "proximity_relations": False}
CACHE_VERSION = 13  # part of the cache key: raise it whenever segmentation or feature code computes something else
POINTING_MARGIN = 0.005


@dataclass
class PerceivedScene:
    """What perception makes of one scene."""

    scene_id: str
    segments: list[Segment]
    features: SceneFeatures
    pointed: int | None  # segment indicated by the arrow tip (scenes without tracks), the training denotation
    object_segment: dict[str, int]  # annotated object id -> matched segment (IoU >= threshold)
    frame: TableFrame | None = None  # the table frame of an RGB-D scene, in which segments have 3D boxes

    @property
    def num_segments(self) -> int:
        return len(self.segments)

    def pointed_by(
        self,
        track: Track | None,
        point: tuple[float, float] | None = None,
        min_frames: int = MIN_FRAMES,
        margin: float = POINTING_MARGIN,
    ) -> int | None:
        """The segment a gesture points at: its skeleton track cast against the segments' 3D boxes (grown by
        ``margin`` metres: a box holds only the surface the camera sees) when there is one, else the segment
        holding ``point`` (a click), else the scene's arrow tip."""
        if track is None and point is not None:
            return box_containing(point, [s.box for s in self.segments])
        if track is None:
            return self.pointed
        if self.frame is None or any(s.box3d is None for s in self.segments):
            raise CorpusError(f"scene {self.scene_id}: a skeleton track needs RGB-D segments with 3D boxes")
        if not self.segments:
            return None
        return self.trace(track, min_frames, margin).segment

    def trace(self, track: Track, min_frames: int = MIN_FRAMES, margin: float = POINTING_MARGIN) -> PointingTrace:
        """Per-frame hits of a skeleton track on this scene's segments, and what the 15-frame rule picks."""
        if self.frame is None or any(s.box3d is None for s in self.segments):
            raise CorpusError(f"scene {self.scene_id}: a skeleton track needs RGB-D segments with 3D boxes")
        lo = np.array([s.box3d[0] for s in self.segments]).reshape(-1, 3) - margin  # type: ignore[index]
        hi = np.array([s.box3d[1] for s in self.segments]).reshape(-1, 3) + margin  # type: ignore[index]
        return pointing_trace(self.frame.to_table(track.elbow), self.frame.to_table(track.hand), lo, hi, min_frames)

    def segment_of(self, object_id: str) -> int | None:
        return self.object_segment.get(object_id)


def _truncated(data: bytes) -> bool:
    """Whether a JPEG or PNG file ends before its end marker (OpenCV decodes such files with a warning)."""
    if data[:2] == b"\xff\xd8":
        return not data.rstrip(b"\x00").endswith(b"\xff\xd9")
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return b"IEND" not in data[-12:]
    return False


def read_image(path: Path, size: tuple[int, int] | None = None) -> np.ndarray:
    """An 8-bit BGR image; an error naming the file if it is missing, unreadable, cut short, or not of the
    ``size`` (width, height) its annotation gives."""
    path = Path(path)
    if not path.is_file():
        raise CorpusError(f"{path}: image is missing")
    data = path.read_bytes()
    if _truncated(data):
        raise CorpusError(f"{path}: image is cut short (no end marker): the file is incomplete")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR) if data else None
    if img is None:
        raise CorpusError(f"{path}: image cannot be read")
    if size is not None and (img.shape[1], img.shape[0]) != tuple(size):
        raise CorpusError(f"{path}: image is {img.shape[1]}x{img.shape[0]} but scenes.json says "
                          f"{size[0]}x{size[1]}")  # fmt: skip
    return img


def _pack(seg: Segment) -> dict:
    mask = None if seg.mask is None else (seg.mask.shape, np.packbits(seg.mask))
    return {"box": seg.box, "mask": mask, "source": seg.source, "box3d": seg.box3d}


def _unpack(blob: dict) -> Segment:
    mask = None
    if blob["mask"] is not None:
        shape, bits = blob["mask"]
        mask = np.unpackbits(bits, count=int(np.prod(shape))).reshape(shape).astype(bool)
    return Segment(box=tuple(blob["box"]), mask=mask, source=blob["source"], box3d=blob.get("box3d"))


def read_depth(scene: Scene) -> tuple[np.ndarray, dict] | None:
    """The scene's 16-bit depth image and camera intrinsics, or None for an RGB-only scene."""
    if scene.depth_image is None:
        return None
    camera = scene.extra.get("camera")
    if not isinstance(camera, dict) or not {"fx", "fy", "cx", "cy"} <= set(camera):
        raise CorpusError(f"{scene.depth_image}: scene {scene.id} has a depth image but no camera "
                          "(fx, fy, cx, cy) in scenes.json")  # fmt: skip
    depth = cv2.imread(str(scene.depth_image), cv2.IMREAD_UNCHANGED)
    if depth is None or depth.ndim != 2 or depth.dtype != np.uint16:
        raise CorpusError(f"{scene.depth_image}: not a single-channel 16-bit depth image")
    return depth, camera


class Perceiver:
    """Segments scenes and computes their features, with a per-image cache."""

    def __init__(
        self,
        mode: str = "auto",
        segmentation: SegmentationParams | None = None,
        features: FeatureParams | None = None,
        match_iou: float = 0.5,
        cache_dir: str | Path | None = None,
        depth: DepthParams | None = None,
    ) -> None:
        if mode not in SEGMENTATION_MODES:
            raise ValueError(f"segmentation mode must be one of {SEGMENTATION_MODES}, got {mode!r}")
        self.mode = mode
        self.segmentation = segmentation or SegmentationParams()
        self.features = features or FeatureParams()
        self.depth = depth or DepthParams()
        self.match_iou = match_iou
        self.cache_dir = Path(cache_dir) if cache_dir is not None else None
        self._memory: dict[str, PerceivedScene] = {}

    def _key(self, scene: Scene) -> str:
        h = hashlib.sha1(scene.clean_image.read_bytes())
        if scene.depth_image is not None:
            h.update(scene.depth_image.read_bytes())
        settings = {
            "v": CACHE_VERSION,
            "mode": self.mode,
            "seg": asdict(self.segmentation),
            "depth": asdict(self.depth) if scene.depth_image is not None else None,
            "user_depth": scene.extra.get("user_depth"),
            "camera": scene.extra.get("camera"),
            "feat": {k: v for k, v in asdict(self.features).items()
                     if k not in FEATURES_ADDED or v != FEATURES_ADDED[k]},  # caches from before they existed stay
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
        frame: TableFrame | None = None
        if path is not None and path.is_file():
            blob = torch.load(path, weights_only=False)
            segments, feats = [_unpack(s) for s in blob["segments"]], blob["features"]
            frame = blob.get("frame")
        else:
            image = read_image(scene.clean_image, (scene.width, scene.height))
            depth = read_depth(scene)
            if depth is not None and depth[0].shape != image.shape[:2]:
                raise CorpusError(f"{scene.depth_image}: depth is {depth[0].shape[1]}x{depth[0].shape[0]}, its "
                                  f"colour image {image.shape[1]}x{image.shape[0]}")  # fmt: skip
            auto = None
            if depth is not None:
                user = scene.extra.get("user_depth")
                auto, frame = segment_rgbd(image, depth[0], depth[1], self.depth,
                                           float(user) if user is not None else None)  # fmt: skip
            if self.mode == "oracle":
                segments = oracle_segments(scene, image, self.segmentation, self.match_iou, auto)
            else:
                segments = auto if auto is not None else segment_rgb(image, self.segmentation)
            feats = scene_features(image, segments, self.features)
            if path is not None:
                atomic_torch_save({"segments": [_pack(s) for s in segments], "features": feats, "frame": frame}, path)
        boxes = [s.box for s in segments]
        matched = match_boxes([o.bbox for o in scene.objects], boxes, self.match_iou)
        object_segment = {scene.objects[i].id: j for i, j in matched.items()}
        pointed = box_containing(scene.arrow_tip, boxes) if scene.arrow_tip is not None else None
        result = PerceivedScene(scene.id, segments, feats, pointed, object_segment, frame)
        self._memory[key] = result
        return result
