"""Axis-aligned boxes ``(x, y, w, h)`` in pixels: overlap and matching."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["Box", "iou", "iou_matrix", "match_boxes", "box_containing", "point_box_distance"]

Box = tuple[float, float, float, float]


def iou(a: Box, b: Box) -> float:
    """Intersection over union of two boxes."""
    ix = max(0.0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def iou_matrix(a: Sequence[Box], b: Sequence[Box]) -> np.ndarray:
    """``[len(a), len(b)]`` IoUs."""
    return np.array([[iou(x, y) for y in b] for x in a], dtype=np.float64).reshape(len(a), len(b))


def match_boxes(a: Sequence[Box], b: Sequence[Box], threshold: float = 0.5) -> dict[int, int]:
    """One-to-one matching of ``a`` to ``b`` maximising total IoU; pairs below ``threshold`` are dropped."""
    if not a or not b:
        return {}
    m = iou_matrix(a, b)
    rows, cols = linear_sum_assignment(-m)
    return {int(r): int(c) for r, c in zip(rows, cols, strict=True) if m[r, c] >= threshold}


def point_box_distance(point: tuple[float, float], box: Box) -> float:
    """Euclidean distance from a point to a box (0 inside)."""
    x, y = point
    dx = max(box[0] - x, 0.0, x - (box[0] + box[2]))
    dy = max(box[1] - y, 0.0, y - (box[1] + box[3]))
    return float(np.hypot(dx, dy))


def box_containing(point: tuple[float, float], boxes: Sequence[Box]) -> int | None:
    """The box that holds the point (the smallest if several), else the nearest; None when there are none."""
    if not boxes:
        return None
    inside = [i for i, b in enumerate(boxes) if point_box_distance(point, b) == 0.0]
    if inside:
        return min(inside, key=lambda i: boxes[i][2] * boxes[i][3])
    return min(range(len(boxes)), key=lambda i: point_box_distance(point, boxes[i]))
