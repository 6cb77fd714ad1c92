"""Object segmentation of RGB-D images (section VI-A): region growing over depth neighbours, merging of
adjacent regions by their colour averages, boxes on the RGB image, and the two filters of the paper (segments
behind the user, boxes with aspect ratio beyond 1:10).

The table is found first, as the dominant plane of the point cloud (RANSAC, then least squares); only points
above it are grown into regions. Its plane gives the table frame (``y`` up from the table, ``x`` along the
camera's right, ``z`` away), in which each segment gets a 3D box: what pointing rays are cast against and what
the 3D relation features read. Colour and depth cannot part two objects of one colour where one stands on or
against the other, so a part whose horizontal face (a support's top) lies below its top is split at the face's
height.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from lsp_torch.perception.segmentation import Segment, filter_boxes

__all__ = ["DepthParams", "TableFrame", "segment_rgbd", "back_project", "fit_table"]


@dataclass(frozen=True)
class DepthParams:
    """Settings of the RGB-D segmenter (``conf/segmentation/auto.yaml``, ``depth``)."""

    plane_tolerance: float = 0.008  # metres from the table plane that still count as table
    ransac_iterations: int = 200
    ransac_points: int = 4000  # points sampled from the cloud for the plane search (a fixed draw: seed 0)
    depth_step: float = 0.012  # max depth difference of neighbours, per metre of depth
    color_step: float = 10.0  # max Lab distance of neighbouring pixels grown into one region
    hue_degrees: float = 14.0  # max hue difference of adjacent regions that merge
    box_gap: float = 0.035  # metres between the 3D boxes of same-coloured parts that still merge
    min_region: int = 40  # regions smaller than this are dropped before merging
    min_area: int = 150
    max_aspect: float = 10.0
    max_depth: float = 3.0  # metres; segments farther away are dropped when the user's depth is not known
    floor_snap: float = 0.02  # metres; a 3D box starting lower than this reaches down to the table
    touch_px: int = 5  # px; the square that regions are grown by when testing that two parts touch in the image
    behind_overlap: float = 0.7  # share of the narrower part's width two parts share when one stands behind the other
    face_bin: float = 0.004  # metres; height band of a horizontal face (a support's top) within a part
    face_min_px: int = 60  # px; a face smaller than this supports nothing
    face_peak: float = 2.0  # a face holds this many times the pixels of the part's median height band
    stack_inside: float = 0.5  # share of what rises above a face that stands over its footprint: a stack
    stack_min_width: float = 0.035  # metres; narrower upper parts stay with their support (a bottle's neck)
    face_degrees: float = 25.0  # a face's normals are within this of the table's up axis


@dataclass(frozen=True)
class TableFrame:
    """Rows of ``rotation``: the table frame's axes in camera coordinates; ``origin``: a point of the table."""

    rotation: np.ndarray  # [3, 3]
    origin: np.ndarray  # [3]

    def to_table(self, p_cam: np.ndarray) -> np.ndarray:
        return (np.asarray(p_cam, float) - self.origin) @ self.rotation.T


def back_project(depth_m: np.ndarray, fx: float, fy: float, cx: float, cy: float) -> np.ndarray:
    """``[H, W, 3]`` camera-frame points of a depth image in metres (zeros where depth is missing)."""
    h, w = depth_m.shape
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    return np.stack([(u - cx) / fx * depth_m, (v - cy) / fy * depth_m, depth_m], -1)


def fit_table(points: np.ndarray, valid: np.ndarray, p: DepthParams) -> TableFrame:
    """The dominant plane (deterministic RANSAC, refined by least squares on its inliers), as a table frame."""
    rng = np.random.default_rng(0)
    pts = points[valid]
    sample = pts[rng.choice(len(pts), size=min(len(pts), p.ransac_points), replace=False)]
    best, best_count = None, -1
    for _ in range(p.ransac_iterations):
        a, b, c = sample[rng.choice(len(sample), 3, replace=False)]
        n = np.cross(b - a, c - a)
        if np.linalg.norm(n) < 1e-9:
            continue
        n = n / np.linalg.norm(n)
        count = int((np.abs((sample - a) @ n) < p.plane_tolerance).sum())
        if count > best_count:
            best, best_count = (n, a), count
    assert best is not None
    n, a = best
    inliers = sample[np.abs((sample - a) @ n) < p.plane_tolerance]
    centre = inliers.mean(0)
    n = np.linalg.svd(inliers - centre, full_matrices=False)[2][2]
    if n @ (-centre) < 0:  # the camera is above the table
        n = -n
    x = np.array([1.0, 0.0, 0.0]) - n[0] * n
    x /= np.linalg.norm(x)
    z = np.cross(x, n) if np.cross(x, n)[2] > 0 else -np.cross(x, n)
    return TableFrame(np.stack([x, n, z]), centre)


def _edges(ok_pair: np.ndarray, idx: np.ndarray, dy: int, dx: int) -> tuple[np.ndarray, np.ndarray]:
    h, w = idx.shape
    return idx[: h - dy, : w - dx][ok_pair], idx[dy:, dx:][ok_pair]


def _hue(ab: np.ndarray) -> np.ndarray:
    return np.degrees(np.arctan2(ab[..., 1], ab[..., 0]))


def segment_rgbd(
    image_bgr: np.ndarray,
    depth_mm: np.ndarray,
    intrinsics: dict[str, float],
    p: DepthParams | None = None,
    user_depth: float | None = None,
) -> tuple[list[Segment], TableFrame]:
    """Segments (ordered left to right, each with its table-frame 3D box) and the table frame."""
    p = p or DepthParams()
    z = depth_mm.astype(np.float64) * float(intrinsics.get("depth_scale", 0.001))
    valid = z > 0
    pts = back_project(z, intrinsics["fx"], intrinsics["fy"], intrinsics["cx"], intrinsics["cy"])
    frame = fit_table(pts, valid, p)
    local = frame.to_table(pts)
    fg = valid & (local[..., 1] > p.plane_tolerance)
    lab = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2LAB).astype(np.float64)
    region, pairs = _depth_regions(fg, z, lab, p)
    if region.max() < 0:
        return [], frame
    objects = _merge_by_hue(region, pairs, lab, p).reshape(z.shape)
    parts = [_Part(objects == g, lab, local, p.touch_px) for g in np.unique(objects[objects >= 0])]
    limit = user_depth if user_depth is not None else p.max_depth
    segments = []
    for part in _split_stacks(_merge_parts(parts, p), lab, local, _facing_up(local, p), p):
        if np.median(z[part.mask]) > limit:
            continue  # behind the user
        ys, xs = np.nonzero(part.mask)
        box = (int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1))
        lo, hi = part.lo.copy(), part.hi.copy()
        lo[1] = 0.0 if lo[1] < p.floor_snap else lo[1]  # objects on the table reach down to it
        box3d = (tuple(float(v) for v in lo), tuple(float(v) for v in hi))
        segments.append(Segment(box=box, mask=part.mask, source="auto", box3d=box3d))
    segments = filter_boxes(segments, p.min_area, p.max_aspect)
    return sorted(segments, key=lambda s: (s.box[0] + s.box[2] / 2, s.box[1])), frame


def _depth_regions(fg: np.ndarray, z: np.ndarray, lab: np.ndarray, p: DepthParams) -> tuple[np.ndarray, np.ndarray]:
    """Regions grown over foreground neighbours near in depth and in colour (flat labels, -1 for background
    and for specks under ``min_region``), and the pairs of regions that touch in depth."""
    h, w = z.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, adj_r, adj_c = [], [], [], []
    for dy, dx in ((0, 1), (1, 0)):
        both = fg[: h - dy, : w - dx] & fg[dy:, dx:]
        z0, z1 = z[: h - dy, : w - dx], z[dy:, dx:]
        near = both & (np.abs(z0 - z1) < p.depth_step * np.maximum(z0, z1))
        similar = np.linalg.norm(lab[: h - dy, : w - dx] - lab[dy:, dx:], axis=2) < p.color_step
        r, c = _edges(near & similar, idx, dy, dx)
        rows.append(r), cols.append(c)
        r, c = _edges(near, idx, dy, dx)
        adj_r.append(r), adj_c.append(c)
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r), np.int8), (r, c)), shape=(h * w, h * w))
    _, labels = connected_components(graph, directed=False)
    labels = np.where(fg.reshape(-1), labels, -1)
    ids, counts = np.unique(labels[labels >= 0], return_counts=True)
    keep = ids[counts >= p.min_region]
    remap = np.full(labels.max() + 2, -1)
    remap[keep] = np.arange(len(keep))
    region = remap[labels]
    ar, ac = region[np.concatenate(adj_r)], region[np.concatenate(adj_c)]
    touch = (ar >= 0) & (ac >= 0) & (ar != ac)
    pairs = np.unique(np.stack([ar[touch], ac[touch]], 1), axis=0) if touch.any() else np.zeros((0, 2), int)
    return region, pairs


def _merge_by_hue(region: np.ndarray, pairs: np.ndarray, lab: np.ndarray, p: DepthParams) -> np.ndarray:
    """Flat object labels (-1 for background): regions joined along touching pairs whose mean chroma (a, b)
    differ in hue by under ``hue_degrees``."""
    n_reg = int(region.max()) + 1
    flat_ab = lab.reshape(-1, 3)[:, 1:] - 128.0
    ok = region >= 0
    sums = np.zeros((n_reg, 2))
    np.add.at(sums, region[ok], flat_ab[ok])
    chroma = sums / np.bincount(region[ok], minlength=n_reg)[:, None]
    hue = _hue(chroma)
    dh = np.abs((hue[pairs[:, 0]] - hue[pairs[:, 1]] + 180.0) % 360.0 - 180.0) if len(pairs) else np.zeros(0)
    merge = pairs[dh < p.hue_degrees]
    merge_graph = coo_matrix((np.ones(len(merge)), (merge[:, 0], merge[:, 1])), shape=(n_reg, n_reg))
    _, groups = connected_components(merge_graph, directed=False)
    return np.where(ok, groups[np.clip(region, 0, None)], -1)


class _Part:
    """A merged region: its mask, hue, and the table-frame box of its points."""

    def __init__(self, mask: np.ndarray, lab: np.ndarray, local: np.ndarray, touch_px: int) -> None:
        self.mask = mask
        self._lab, self._local, self._touch = lab, local, touch_px
        self.update()

    def update(self) -> None:
        self.hue = float(_hue(self._lab[self.mask][:, 1:].mean(0) - 128.0))
        q = self._local[self.mask]
        self.lo, self.hi = np.percentile(q, 2, axis=0), np.percentile(q, 98, axis=0)
        self.grown = cv2.dilate(self.mask.astype(np.uint8), np.ones((self._touch, self._touch), np.uint8)).astype(bool)


def _merge_parts(parts: list[_Part], p: DepthParams) -> list[_Part]:
    """Join parts of one colour that touch in the image and whose 3D boxes touch, though their surfaces
    do not meet in depth (a mug's handle); parts one straight behind the other may be further apart (a bowl's
    outside and the far wall of its inside)."""
    merged = True
    while merged:
        merged = False
        for i in range(len(parts)):
            for j in range(i + 1, len(parts)):
                a, b = parts[i], parts[j]
                if abs((a.hue - b.hue + 180.0) % 360.0 - 180.0) > p.hue_degrees or not (a.grown & b.mask).any():
                    continue
                gap = np.maximum(a.lo - b.hi, b.lo - a.hi).max()
                across = min(a.hi[0], b.hi[0]) - max(a.lo[0], b.lo[0])
                aligned = across >= p.behind_overlap * min(a.hi[0] - a.lo[0], b.hi[0] - b.lo[0])  # one behind the other
                if gap < p.box_gap or (aligned and gap < 2 * p.box_gap):
                    a.mask = a.mask | b.mask
                    a.update()
                    del parts[j]
                    merged = True
                    break
            if merged:
                break
    return parts


def _facing_up(local: np.ndarray, p: DepthParams) -> np.ndarray:
    """Pixels whose surface normal (from the table-frame point map's image gradients) is within
    ``face_degrees`` of the table's up axis."""
    normal = np.cross(np.gradient(local, axis=1), np.gradient(local, axis=0))
    length = np.linalg.norm(normal, axis=2)
    return np.abs(normal[..., 1]) >= np.cos(np.radians(p.face_degrees)) * np.maximum(length, 1e-12)


def _split_stacks(parts: list[_Part], lab: np.ndarray, local: np.ndarray, up: np.ndarray, p: DepthParams
                  ) -> list[_Part]:  # fmt: skip
    """Split parts that are one object standing on another of its colour: the support's top is a horizontal
    face (a peak of the part's height histogram) below the part's top, and what rises above it stands over
    the face's footprint (a bowl's walls surround its floor instead) and is wider than a bottle's neck."""
    out: list[_Part] = []
    todo = list(parts)
    while todo:
        part = todo.pop()
        upper = _stacked_on_face(part.mask, local, up, p)
        if upper is None:
            out.append(part)
            continue
        todo.append(_Part(part.mask & ~upper, lab, local, p.touch_px))
        todo.append(_Part(upper, lab, local, p.touch_px))
    return out


def _stacked_on_face(mask: np.ndarray, local: np.ndarray, up: np.ndarray, p: DepthParams) -> np.ndarray | None:
    """The mask of the object that rises above the lowest horizontal face of ``mask`` that ends an object, or
    None. What rises above stands on the face (a stack), or beside or in front of it (a taller object of the
    same colour, whose points below the face's height are then the ones outside the face's footprint); walls
    around the face (a bowl's floor) split nothing."""
    q, facing = local[mask], up[mask]
    y, xz = q[:, 1], q[:, [0, 2]]
    if len(y) < 2 * p.face_min_px:
        return None
    bins = np.floor((y - y.min()) / p.face_bin).astype(int)
    counts, every = np.bincount(bins[facing], minlength=bins.max() + 1), np.bincount(bins)
    floor = p.face_peak * np.median(every[every > 0])
    for b in np.nonzero((counts >= p.face_min_px) & (counts >= floor))[0]:
        if b + 1 < len(counts) and counts[b + 1] > counts[b]:
            continue  # not the peak of its face
        above = y > y.min() + (b + 1.5) * p.face_bin  # the face's band and one more for depth noise
        if above.sum() < p.face_min_px:
            continue
        face = (bins == b) & facing
        over_face = _in_hull(xz[face], xz)
        if over_face[above].mean() < p.stack_inside:  # not standing on the face: beside it, or around it
            if _in_hull(xz[above], xz[face].mean(0, keepdims=True))[0]:
                continue  # walls around the face
            above = above | ~over_face
        width = np.percentile(xz[above], 98, axis=0) - np.percentile(xz[above], 2, axis=0)
        if width.max() < p.stack_min_width or (~above).sum() < p.face_min_px:
            continue
        upper = np.zeros(mask.shape, bool)
        upper[mask] = above
        n, comp, stats, _ = cv2.connectedComponentsWithStats(upper.astype(np.uint8), connectivity=8)
        big = [c for c in range(1, n) if stats[c, cv2.CC_STAT_AREA] >= p.face_min_px]
        if big:
            return np.isin(comp, big)
    return None


def _in_hull(hull_xz: np.ndarray, xz: np.ndarray, cell: float = 0.005) -> np.ndarray:
    """Which points ``xz`` lie within the convex hull of ``hull_xz`` grown by a cell, on a grid of ``cell``
    metres."""
    lo = np.minimum(hull_xz.min(0), xz.min(0)) - 2 * cell
    cells = lambda v: np.floor((v - lo) / cell).astype(np.int32)  # noqa: E731
    size = cells(np.maximum(hull_xz.max(0), xz.max(0))) + 3
    canvas = np.zeros((size[1], size[0]), np.uint8)
    cv2.fillConvexPoly(canvas, cv2.convexHull(cells(hull_xz)), 1)
    canvas = cv2.dilate(canvas, np.ones((3, 3), np.uint8))
    g = cells(xz)
    return canvas[g[:, 1], g[:, 0]].astype(bool)
