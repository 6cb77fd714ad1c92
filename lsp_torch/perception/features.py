"""Feature tensors of a segmented scene: φ_cat(e) per segment and φ_rel(e1, e2) per ordered pair.

Category features (section VII-A): a compact HOG descriptor (OpenCV) of the segment's crop with the background
greyed out, an RGB colour histogram of its pixels, and box geometry normalised by the image and by the scene's
largest segment (size words need geometry: HOG and colour alone only reach 0.82 on GRE3D3 sizes). Each block is
normalised on its own scale so that no block drowns the others.
Relation features: overlap, centre and edge offsets normalised by box sizes, distance, size ratio and the
contact of one box's bottom edge with the other's top. When segments come from depth (their ``box3d`` in the
table frame), both gain metric terms: the 3D extent of each segment, and per pair support (one resting on the
other), height difference, distance and the sideways and depth offsets in metres; they are zero without depth,
so RGB and RGB-D scenes share one feature layout. With ``mask_relations`` the pairs also get contact terms from
the segments' pixels rather than their boxes (a box that holds a second object says both touch it). With
``proximity_relations`` they get sparse proximity terms: the gap between the two boxes in their sizes (next to,
beside, by), and whether each is the other's nearest segment. Dense offsets standardised over a 15-object
scene separate the few neighbouring pairs only with weights an L2 penalty keeps small.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
import torch

from lsp_torch.perception.segmentation import Segment

__all__ = ["FeatureParams", "SceneFeatures", "scene_features", "CAT_BLOCKS", "REL_NAMES", "REL3D_NAMES",
           "MASK_REL_NAMES", "PROXIMITY_REL_NAMES", "GEOMETRY_NAMES"]

GEOMETRY_NAMES = (
    "area", "width", "height", "centre_x", "centre_y", "left", "top", "right", "bottom",
    "log_aspect", "fill", "area_vs_largest", "height_vs_tallest", "width_vs_widest",
)  # fmt: skip
REL_NAMES = (
    "overlap_of_first", "overlap_of_second", "dx_centre", "dy_centre", "dx_image", "dy_image",
    "left_minus_right", "right_minus_left", "top_minus_bottom", "bottom_minus_top", "bottom_minus_bottom",
    "distance", "log_area_ratio", "horizontal_overlap", "contact_on_top", "contact_below",
)  # fmt: skip
REL3D_NAMES = ("support_3d", "height_difference_3d", "distance_3d", "dx_3d", "dz_3d")
#: With ``mask_relations``: the share of the first segment's lower outline lying on the second's pixels (resting
#: on it in the picture), and the share of its whole outline that does (touching it).
MASK_REL_NAMES = ("mask_rests_on", "mask_touches")
#: With ``proximity_relations``: exp(−g²/2) of the boxes' gap g in the geometric mean of their sides, and whether
#: the second is the first's nearest segment by that gap, and the first the second's.
PROXIMITY_REL_NAMES = ("adjacency", "nearest_of_first", "nearest_of_second")
SHAPE3D_NAMES = ("width_3d", "height_3d", "depth_3d")
CAT_BLOCKS = ("hog", "color", "geometry", "shape3d")
#: The vertical gap (in heights of the first box) at which the picture's "on"/"below" evidence peaks, and its
#: spread: a small object resting on another overlaps its top by a little in a perspective view.
ON_GAP, ON_GAP_SPREAD = 0.15, 0.15
#: Metres: how far the bottom of one 3D box may sit from the top of another and still rest on it (the spread of
#: the "resting" term), and the height above the table from which a box counts as lifted at all.
RESTING_SPREAD_M, LIFTED_M = 0.015, 0.01


@dataclass(frozen=True)
class FeatureParams:
    """Settings of the feature extractor (``conf/features/default.yaml``)."""

    hog_size: int = 32  # crops are resized to hog_size x hog_size
    hog_cell: int = 8
    hog_block: int = 16
    hog_bins: int = 9
    color_bins: int = 4  # per channel, so color_bins**3 histogram bins
    mask_relations: bool = False  # add the mask contact terms (MASK_REL_NAMES) to the relation features
    mask_contact_px: int = 3  # px: how near another segment's pixels must lie to touch an outline
    proximity_relations: bool = False  # add the box proximity terms (PROXIMITY_REL_NAMES) to the relation features


@dataclass
class SceneFeatures:
    """All features of one scene.

    ``cat``: ``[E, D_cat]`` float32, the blocks of ``cat_blocks`` side by side; ``rel``: ``[E, E, D_rel]``
    float32 (the diagonal is zero); ``boxes``: ``[E, 4]`` (x, y, w, h) in pixels.
    """

    cat: torch.Tensor
    rel: torch.Tensor
    boxes: torch.Tensor
    image_size: tuple[int, int]  # width, height
    cat_blocks: dict[str, slice] = field(default_factory=dict)

    @property
    def num_segments(self) -> int:
        return int(self.cat.shape[0])

    def block(self, name: str) -> torch.Tensor:
        return self.cat[:, self.cat_blocks[name]]


def _hog_descriptor(p: FeatureParams) -> cv2.HOGDescriptor:
    s = p.hog_size
    return cv2.HOGDescriptor(
        (s, s), (p.hog_block, p.hog_block), (p.hog_cell, p.hog_cell), (p.hog_cell, p.hog_cell), p.hog_bins
    )


def _hog(gray: np.ndarray, seg: Segment, hog: cv2.HOGDescriptor, p: FeatureParams) -> np.ndarray:
    x, y, w, h = seg.box
    crop = gray[y : y + h, x : x + w].astype(np.float32)
    if seg.mask is not None:
        m = seg.mask[y : y + h, x : x + w]
        crop = np.where(m, crop, 128.0)
    crop = cv2.resize(crop, (p.hog_size, p.hog_size), interpolation=cv2.INTER_AREA).astype(np.uint8)
    v = hog.compute(crop).reshape(-1)
    return v / (np.linalg.norm(v) + 1e-6)


def _color_hist(rgb: np.ndarray, seg: Segment, bins: int) -> np.ndarray:
    x, y, w, h = seg.box
    pix = rgb[y : y + h, x : x + w]
    if seg.mask is not None:
        pix = pix[seg.mask[y : y + h, x : x + w]]
    pix = pix.reshape(-1, 3).astype(np.int64) * bins // 256
    idx = (pix[:, 0] * bins + pix[:, 1]) * bins + pix[:, 2]
    hist = np.bincount(idx, minlength=bins**3).astype(np.float64)
    return hist / max(hist.sum(), 1.0)


def _geometry(boxes: np.ndarray, areas: np.ndarray, width: int, height: int) -> np.ndarray:
    x, y, w, h = boxes.T
    out = np.stack(
        [
            w * h / (width * height),
            w / width,
            h / height,
            (x + w / 2) / width,
            (y + h / 2) / height,
            x / width,
            y / height,
            (x + w) / width,
            (y + h) / height,
            np.log(w / np.maximum(h, 1)),
            areas / np.maximum(w * h, 1),
            w * h / max((w * h).max(), 1),
            h / max(h.max(), 1),
            w / max(w.max(), 1),
        ],
        axis=1,
    )
    return out


def _pairs(boxes: np.ndarray, width: int, height: int) -> np.ndarray:
    """``[E, E, len(REL_NAMES)]`` spatial features of (first=row, second=column)."""
    x, y, w, h = (boxes[:, i].astype(np.float64) for i in range(4))
    x1, y1 = x + w, y + h
    cx, cy = x + w / 2, y + h / 2
    a = lambda v: v[:, None]  # noqa: E731  (first of the pair)
    b = lambda v: v[None, :]  # noqa: E731  (second of the pair)
    ix = np.clip(np.minimum(a(x1), b(x1)) - np.maximum(a(x), b(x)), 0, None)
    iy = np.clip(np.minimum(a(y1), b(y1)) - np.maximum(a(y), b(y)), 0, None)
    inter = ix * iy
    area = w * h
    hov = ix / np.maximum(np.minimum(a(w), b(w)), 1)
    gap_on = (a(y1) - b(y)) / b(h)  # bottom of first vs top of second, in heights of the second
    gap_below = (b(y1) - a(y)) / a(h)
    feats = [
        inter / a(area),
        inter / b(area),
        (a(cx) - b(cx)) / b(w),
        (a(cy) - b(cy)) / b(h),
        (a(cx) - b(cx)) / width,
        (a(cy) - b(cy)) / height,
        (a(x) - b(x1)) / b(w),
        (a(x1) - b(x)) / b(w),
        (a(y) - b(y1)) / b(h),
        (a(y1) - b(y)) / b(h),
        (a(y1) - b(y1)) / b(h),
        np.hypot(a(cx) - b(cx), a(cy) - b(cy)) / np.hypot(width, height),
        np.log(a(area) / b(area)),
        hov,
        hov * np.exp(-((gap_on - ON_GAP) ** 2) / (2 * ON_GAP_SPREAD**2)),
        hov * np.exp(-((gap_below - ON_GAP) ** 2) / (2 * ON_GAP_SPREAD**2)),
    ]
    out = np.stack(feats, axis=2)
    idx = np.arange(len(boxes))
    out[idx, idx] = 0.0
    return out


def _pairs_3d(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``[E, E, len(REL3D_NAMES)]`` metric terms of (first=row, second=column) from table-frame boxes."""
    a = lambda v: v[:, None]  # noqa: E731
    b = lambda v: v[None, :]  # noqa: E731
    c = (lo + hi) / 2
    ox = np.clip(np.minimum(a(hi[:, 0]), b(hi[:, 0])) - np.maximum(a(lo[:, 0]), b(lo[:, 0])), 0, None)
    oz = np.clip(np.minimum(a(hi[:, 2]), b(hi[:, 2])) - np.maximum(a(lo[:, 2]), b(lo[:, 2])), 0, None)
    first_area = np.maximum((hi[:, 0] - lo[:, 0]) * (hi[:, 2] - lo[:, 2]), 1e-6)
    resting = np.exp(-(((a(lo[:, 1]) - b(hi[:, 1])) / RESTING_SPREAD_M) ** 2)) * (a(lo[:, 1]) > LIFTED_M)
    feats = [
        resting * ox * oz / a(first_area),
        a(c[:, 1]) - b(c[:, 1]),
        np.linalg.norm(c[:, None, :] - c[None, :, :], axis=-1),
        a(c[:, 0]) - b(c[:, 0]),
        a(c[:, 2]) - b(c[:, 2]),
    ]
    out = np.stack(feats, axis=2)
    idx = np.arange(len(lo))
    out[idx, idx] = 0.0
    return out


def _pairs_proximity(boxes: np.ndarray) -> np.ndarray:
    """``[E, E, len(PROXIMITY_REL_NAMES)]`` proximity of (first=row, second=column) from their boxes."""
    x, y, w, h = (boxes[:, i].astype(np.float64) for i in range(4))
    gx = np.clip(np.maximum(x[:, None], x[None, :]) - np.minimum((x + w)[:, None], (x + w)[None, :]), 0, None)
    gy = np.clip(np.maximum(y[:, None], y[None, :]) - np.minimum((y + h)[:, None], (y + h)[None, :]), 0, None)
    side = np.sqrt(np.maximum(w * h, 1.0))
    gap = np.hypot(gx, gy) / np.sqrt(side[:, None] * side[None, :])
    n = len(boxes)
    idx = np.arange(n)
    gap[idx, idx] = np.inf
    nearest = (gap <= gap.min(axis=1, keepdims=True)) & np.isfinite(gap) if n > 1 else np.zeros((n, n), bool)
    out = np.stack([np.exp(-(gap**2) / 2), nearest, nearest.T], axis=2).astype(np.float64)
    out[idx, idx] = 0.0
    return out


def _pairs_masks(segments: list[Segment], contact_px: int) -> np.ndarray:
    """``[E, E, len(MASK_REL_NAMES)]`` contact of (first=row, second=column) from the segments' pixels (zero for
    a segment without a mask)."""
    n = len(segments)
    out = np.zeros((n, n, len(MASK_REL_NAMES)))
    masks = [s.mask if s.mask is not None and s.mask.any() else None for s in segments]
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * contact_px + 1,) * 2)
    near = [cv2.dilate(m.astype(np.uint8), kernel).astype(bool) if m is not None else None for m in masks]
    for i, m in enumerate(masks):
        if m is None:
            continue
        outline = m & ~cv2.erode(m.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        lower = m.copy()
        lower[:-1] &= ~m[1:]  # pixels with none of the segment below them
        for j, other in enumerate(near):
            if j == i or other is None:
                continue
            out[i, j, 0] = (lower & other).sum() / max(lower.sum(), 1)
            out[i, j, 1] = (outline & other).sum() / max(outline.sum(), 1)
    return out


def scene_features(
    image_bgr: np.ndarray, segments: list[Segment], params: FeatureParams | None = None
) -> SceneFeatures:
    """Compute every category and relation feature of a scene's segments in one call."""
    p = params or FeatureParams()
    height, width = image_bgr.shape[:2]
    gray = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)
    rgb = image_bgr[:, :, ::-1]
    hog = _hog_descriptor(p)
    boxes = np.array([s.box for s in segments], dtype=np.float64).reshape(-1, 4)
    areas = np.array([s.area for s in segments], dtype=np.float64)
    hogs = np.stack([_hog(gray, s, hog, p) for s in segments]) if segments else np.zeros((0, hog.getDescriptorSize()))
    colors = (
        np.stack([_color_hist(rgb, s, p.color_bins) for s in segments]) if segments else np.zeros((0, p.color_bins**3))
    )
    geom = _geometry(boxes, areas, width, height) if segments else np.zeros((0, len(GEOMETRY_NAMES)))
    has_3d = bool(segments) and all(s.box3d is not None for s in segments)
    if has_3d:
        lo = np.array([s.box3d[0] for s in segments], dtype=np.float64)  # type: ignore[index]
        hi = np.array([s.box3d[1] for s in segments], dtype=np.float64)  # type: ignore[index]
        shape3d = hi - lo
    else:
        shape3d = np.zeros((len(segments), len(SHAPE3D_NAMES)))
    blocks = {"hog": hogs, "color": colors, "geometry": geom, "shape3d": shape3d}
    slices, start = {}, 0
    for name in CAT_BLOCKS:
        slices[name] = slice(start, start + blocks[name].shape[1])
        start += blocks[name].shape[1]
    cat = np.concatenate([blocks[n] for n in CAT_BLOCKS], axis=1)
    rel = _pairs(boxes, width, height) if segments else np.zeros((0, 0, len(REL_NAMES)))
    n = len(segments)
    rel3d = _pairs_3d(lo, hi) if has_3d else np.zeros((n, n, len(REL3D_NAMES)))
    parts = [rel, rel3d]
    if p.mask_relations:
        parts.append(_pairs_masks(segments, p.mask_contact_px))
    if p.proximity_relations:
        parts.append(_pairs_proximity(boxes))
    rel = np.concatenate(parts, axis=2)
    return SceneFeatures(
        cat=torch.tensor(cat, dtype=torch.float32),
        rel=torch.tensor(rel, dtype=torch.float32),
        boxes=torch.tensor(boxes, dtype=torch.float32),
        image_size=(width, height),
        cat_blocks=slices,
    )
