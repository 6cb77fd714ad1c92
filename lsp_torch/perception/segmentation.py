"""Object segmentation of RGB images without the annotation (section VI-A of the seed paper, for RGB).

Foreground is every pixel that is saturated, or that lies outside the picture's background: the large smooth
regions along the picture's edge (a floor and walls, a white page) and thin regions lying mostly on the edge (a
frame). Grey objects on white are found that way; lines and slivers of walls that the background's region
growing left out are removed by a morphological opening of that grey foreground. Its flat faces (a cube's, drawn
without outlines) are set apart from its shaded regions (balls, cones), so that a ball half behind a cube whose
grey it matches along the seam is not grown into the cube; faces merge only with faces. On noise-free pictures
(renderings), edges inside the shaded grey foreground also bar region growing, and two shaded grey regions whose
lightness steps at their seam stay apart (a ball behind a cone). Region growing then joins
neighbouring foreground pixels of similar Lab colour, which splits the renders into faces (a cube shows up to
three, each shaded differently and bounded by black outlines). Adjacent regions of the same hue, or both grey,
are then merged greedily, most convex union first: a face group is accepted as one object while
the convex hull of its pixels is almost entirely covered by foreground (other objects in front count as
cover, so occluded objects still merge, while a small cube on a large one, or a cube in front of a cube of
the same colour, leaves background inside the hull and stays apart). Two regions meeting along a straight seam that is
long for their size merge from a lower cover: a box's faces meet along an edge, and its hull holds a face the
camera does not tell from the table (the top of a white box on a white table). Boxes with aspect ratio beyond 1:10 and
specks are dropped. ``oracle`` segmentation takes the annotated boxes instead, for ablations.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from lsp_torch.data.corpus import Scene

__all__ = ["Segment", "SegmentationParams", "segment_rgb", "oracle_segments", "filter_boxes", "background_mask"]


@dataclass(frozen=True)
class SegmentationParams:
    """Settings of the RGB segmenter (``conf/segmentation/auto.yaml``)."""

    saturation: float = 0.3  # min (max-min)/max of a foreground pixel
    value: float = 0.12  # min brightness of a foreground pixel (outlines are black)
    color_step: float = 18.0  # max Lab distance between neighbouring pixels of one region
    min_region: int = 100  # regions smaller than this (JPEG slivers along outlines) are ignored
    hue_degrees: float = 30.0  # max angle between mean (a, b) chroma of regions that may merge
    cover: float = 0.97  # min share of a merged group's convex hull that is foreground
    gap: int = 3  # outline width bridged when testing adjacency, in pixels
    min_area: int = 150  # specks below this are dropped
    max_aspect: float = 10.0  # boxes with aspect ratio beyond 1:max_aspect are dropped
    background_step: float = 6.0  # max Lab distance between neighbouring pixels of one background region
    background_area: float = 0.02  # min share of the picture a background region covers
    edge_band: float = 0.02  # width of the picture's edge band, as a share of its shorter side
    edge_share: float = 0.01  # min share of the edge band a background region covers
    background_tolerance: float = 5.0  # Lab; background pixels this far from their region's smooth fit are not (0: off)
    background_blur: float = 1.0  # px; Gaussian sigma of the smoothing before that comparison (sensor noise)
    background_seed: int = 20  # px; such pixels leave the background only beside a non-background part this large
    grey_chroma: float = 8.0  # Lab chroma below which a region is grey (merges only with grey regions)
    grey_opening: int = 5  # px; opening of the grey foreground, which removes lines and wall slivers
    flat_step: float = 1.0  # Lab; grey pixels this close to all four neighbours form flat faces (0: off)
    face_smooth: float = 0.25  # max share of a flat face's foreground rim that fades smoothly into shading
    band_width: float = 3.3  # px; flat regions no pixel of which lies this far inside may be shading bands
    canny_low: int = 50  # Canny thresholds of the edges that bar region growing inside shaded grey foreground
    canny_high: int = 150  # (0: no edges)
    edge_inset: int = 5  # px; edges this close to the foreground's border are silhouettes, not seams
    edge_noise: float = 1.0  # Lab; edges only on pictures whose background steps less than this on average
    seam_step: float = 8.0  # Lab; shaded grey regions whose shading steps more than this at their seam stay apart
    junction_radius: int = 7  # px; the disc around a rim pixel that tells a concave silhouette from a straight one
    junction_share: float = 0.65  # rim pixels whose disc is more foreground than this bar growing (1: off)
    contact: float = 3.0  # regions meeting along a straight seam this many times the smaller one's side long
    contact_cover: float = 0.8  # merge from this cover up (0 contact: off)
    contact_bend: float = 1.5  # px; sd of the seam's pixels off its line beyond which it is no straight edge


@dataclass(frozen=True)
class Segment:
    """One image segment: its box ``(x, y, w, h)`` and, where known, its pixel mask."""

    box: tuple[int, int, int, int]
    mask: np.ndarray | None = None  # bool [H, W]
    source: str = "auto"  # "auto" or the annotated object id for oracle segments
    box3d: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None  # table frame, RGB-D only

    @property
    def area(self) -> int:
        return int(self.mask.sum()) if self.mask is not None else self.box[2] * self.box[3]


def _channel_max(image: np.ndarray) -> np.ndarray:
    """Per-pixel maximum over the colour channels."""
    b, g, r = cv2.split(image)
    return cv2.max(cv2.max(b, g), r)


def _channel_min(image: np.ndarray) -> np.ndarray:
    b, g, r = cv2.split(image)
    return cv2.min(cv2.min(b, g), r)


def _square_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Squared Lab distance per pixel (thresholds compare squares: no square root over the picture)."""
    d = a - b
    return np.einsum("...c,...c->...", d, d)


@dataclass(frozen=True)
class _Steps:
    """Squared Lab distances between neighbouring pixels: ``across`` to the right neighbour ([H, W-1]), ``down`` to
    the one below ([H-1, W]). Computed once a picture: region growing and flat faces all read them."""

    across: np.ndarray
    down: np.ndarray

    @staticmethod
    def of(lab: np.ndarray) -> _Steps:
        return _Steps(_square_distance(lab[:, :-1], lab[:, 1:]), _square_distance(lab[:-1], lab[1:]))

    def largest(self) -> np.ndarray:
        """Each pixel's largest squared step to one of its four neighbours (0 towards the picture's edge)."""
        h, w = self.down.shape[0] + 1, self.across.shape[1] + 1
        out = np.zeros((h, w), np.float32)
        np.maximum(out[:, :-1], self.across, out=out[:, :-1])
        np.maximum(out[:, 1:], self.across, out=out[:, 1:])
        np.maximum(out[:-1], self.down, out=out[:-1])
        np.maximum(out[1:], self.down, out=out[1:])
        return out


def _grow(steps: _Steps, mask: np.ndarray, step: float) -> np.ndarray:
    """Label map of the connected regions of ``mask`` whose neighbouring pixels differ by under ``step`` in
    Lab (-1 outside ``mask``), labelled in raster order of their first pixel."""
    h, w = mask.shape
    # Pixels on the even points of a doubled grid, the links between neighbours on the points between them:
    # connected components of that grid are the regions.
    grid = np.zeros((2 * h - 1, 2 * w - 1), np.uint8)
    grid[::2, ::2] = mask
    grid[::2, 1::2] = mask[:, :-1] & mask[:, 1:] & (steps.across < step * step)
    grid[1::2, ::2] = mask[:-1] & mask[1:] & (steps.down < step * step)
    _, labels = cv2.connectedComponents(grid, connectivity=4, ltype=cv2.CV_32S)
    return labels[::2, ::2] - 1


def background_mask(lab: np.ndarray, p: SegmentationParams, steps: _Steps | None = None) -> np.ndarray:
    """Pixels of the picture's background: smooth regions that are large and reach the edge band, or that lie
    mostly inside it. ``steps`` are ``lab``'s neighbour steps when already known."""
    labels = _grow(steps or _Steps.of(lab), np.ones(lab.shape[:2], dtype=bool), p.background_step)
    h, w = labels.shape
    m = max(2, int(p.edge_band * min(h, w)))
    band = np.ones((h, w), dtype=bool)
    band[m : h - m, m : w - m] = False
    ids, counts = np.unique(labels, return_counts=True)
    area = dict(zip(ids.tolist(), counts.tolist(), strict=True))
    on_band, n_band = np.unique(labels[band], return_counts=True)
    large = p.background_area * h * w
    keep = [int(b) for b, n in zip(on_band.tolist(), n_band.tolist(), strict=True)
            if (area[b] >= large and n >= p.edge_share * band.sum()) or n >= 0.5 * area[b]]  # fmt: skip
    background = np.isin(labels, keep)
    if p.background_tolerance > 0:
        off = _off_background(lab, labels, [b for b in keep if area[b] >= large], p)
        _, rest, stats, _ = cv2.connectedComponentsWithStats((~background).astype(np.uint8), connectivity=8)
        objects = np.isin(rest, np.flatnonzero(stats[:, cv2.CC_STAT_AREA] >= p.background_seed)) & ~background
        background &= ~_touching(off, objects, p.gap)
    return background


def _touching(mask: np.ndarray, other: np.ndarray, gap: int) -> np.ndarray:
    """The connected parts of ``mask`` within ``gap`` px of ``other``: the lit side of a white ball lies against
    its shaded side, while a pool of light on the floor, which no quadratic fit follows, lies apart from
    everything."""
    n, parts = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    if n <= 1:
        return mask
    near = cv2.dilate(other.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * gap + 1,) * 2))
    hit = np.unique(parts[near.astype(bool) & mask])
    return np.isin(parts, hit[hit > 0])


def _off_background(lab: np.ndarray, labels: np.ndarray, regions: list[int], p: SegmentationParams) -> np.ndarray:
    """Pixels of the large background regions whose smoothed colour strays more than ``background_tolerance``
    Lab from a quadratic fit of their region's colour over the picture: region growing follows a gradual
    shading from a white table into a white ball, the fit of the table does not."""
    h, w = labels.shape
    smooth = cv2.GaussianBlur(lab, (0, 0), p.background_blur) if p.background_blur > 0 else lab

    def quadratic(ys: np.ndarray, xs: np.ndarray) -> np.ndarray:
        y, x = ys.astype(np.float32) / h - 0.5, xs.astype(np.float32) / w - 0.5
        return np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=1)

    off = np.zeros((h, w), dtype=bool)
    windows = ndimage.find_objects(labels + 1)
    tol = p.background_tolerance**2
    for r in regions:
        win = windows[r]
        inside = labels[win] == r
        ys, xs = np.nonzero(inside)
        ys, xs = ys + win[0].start, xs + win[1].start
        k = max(1, len(ys) // 5000)  # the fit on about 5,000 of the region's pixels
        a, b = quadratic(ys[::k], xs[::k]), smooth[ys[::k], xs[::k]]
        keep = np.ones(len(a), dtype=bool)
        for _ in range(3):  # refit without the pixels of objects the region grew into
            coef = np.linalg.solve(a[keep].T @ a[keep] + 1e-6 * np.eye(6), a[keep].T @ b[keep])
            keep = np.linalg.norm(a @ coef - b, axis=1) < p.background_tolerance
            if keep.mean() < 0.5:
                break
        if keep.mean() < 0.5:  # a textured or unevenly lit surface, which no quadratic describes: left as grown
            continue
        y = (np.arange(win[0].start, win[0].stop, dtype=np.float32) / h - 0.5)[:, None, None]
        x = (np.arange(win[1].start, win[1].stop, dtype=np.float32) / w - 0.5)[None, :, None]
        coef = coef.astype(np.float32)
        fit = (coef[0] + y * coef[2] + y * y * coef[5]) + x * (coef[1] + y * coef[4] + x * coef[3])
        # Both the smoothed and the raw colour stray: smoothing alone would spread an object's rim outwards.
        off[win] |= inside & (_square_distance(smooth[win], fit) > tol) & (_square_distance(lab[win], fit) > tol)
    if p.gap > 0:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * p.gap + 1,) * 2)
        off = cv2.morphologyEx(off.astype(np.uint8), cv2.MORPH_CLOSE, kernel).astype(bool)
    return off


def _regions(image_bgr: np.ndarray, p: SegmentationParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Label map of colour-grown regions over foreground pixels (-1 elsewhere), the Lab image, the flat faces'
    pixels, and whether edges split the shaded grey foreground (then seams keep its regions apart)."""
    mx, mn = _channel_max(image_bgr).astype(np.float32) / 255.0, _channel_min(image_bgr).astype(np.float32) / 255.0
    sat = (mx - mn) / np.maximum(mx, 1e-6)
    bright = mx > p.value
    lab = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2LAB).astype(np.float32)
    fg = (sat > p.saturation) & bright
    steps = _Steps.of(lab)
    background = background_mask(lab, p, steps)
    if background.any():
        # Grey foreground stays clear of coloured objects by the outline gap: their anti-aliased rims are grey.
        near = cv2.dilate(fg.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * p.gap + 1,) * 2))
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (p.grey_opening, p.grey_opening))
        grey = (~background & bright & ~near.astype(bool)).astype(np.uint8)
        grey = cv2.morphologyEx(grey, cv2.MORPH_OPEN, kernel).astype(bool)
        if p.flat_step > 0:
            return _split_grey(image_bgr, lab, steps, fg, grey, background, kernel, p)
        fg |= grey
    return _grow(steps, fg, p.color_step), lab, np.zeros(fg.shape, dtype=bool), False


def _split_grey(image_bgr: np.ndarray, lab: np.ndarray, steps: _Steps, fg: np.ndarray, grey: np.ndarray,
                background: np.ndarray, kernel: np.ndarray, p: SegmentationParams
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:  # fmt: skip
    """``_regions`` where grey objects may stand behind one another without outlines: flat faces grow apart from
    shaded regions, and on noise-free pictures edges inside the shaded grey foreground bar region growing."""
    faces = _flat_faces(lab, steps, grey, kernel, p)
    flat = faces >= 0
    rest = cv2.morphologyEx((grey & ~flat).astype(np.uint8), cv2.MORPH_OPEN, kernel).astype(bool)
    seams = _noise_free(lab, background, p)
    if seams:
        barrier = (_shading_edges(image_bgr, fg | grey, p) | _junctions(grey, p)) & rest
    else:
        barrier = np.zeros(rest.shape, dtype=bool)
    labels = _grow(steps, (fg | (rest & ~barrier)) & ~flat, p.color_step)
    if barrier.any():
        # Edge pixels and the specks between edges go to the regions beside them (within the outline gap).
        ids, counts = np.unique(labels[labels >= 0], return_counts=True)
        labels[rest & np.isin(labels, ids[counts < p.min_region])] = -1
        for _ in range(p.gap):
            near = cv2.dilate((labels + 1).astype(np.float32), np.ones((3, 3), np.uint8)).astype(np.int32) - 1
            labels = np.where(rest & (labels < 0) & (near >= 0), near, labels)
    # The lines between a cube's faces (left out of both) go to the faces beside them.
    lines = grey & ~flat & ~rest
    near = cv2.dilate((faces + 1).astype(np.float32), np.ones((3, 3), np.uint8), iterations=2)
    near = near.astype(np.int32) - 1
    faces = np.where(lines & (near >= 0) & (labels < 0), near, faces)
    flat = faces >= 0
    faces[flat] += labels.max() + 1
    return np.where(flat, faces, labels), lab, flat, seams


def _noise_free(lab: np.ndarray, background: np.ndarray, p: SegmentationParams) -> bool:
    """Whether neighbouring background pixels step less than ``edge_noise`` Lab on average (a rendering, not a
    photo): on noisy pictures fixed Canny thresholds find texture and noise inside objects. False when
    ``canny_high`` is 0."""
    both = background[:, :-1] & background[:, 1:]
    if p.canny_high <= 0 or not both.any():
        return False
    return float(np.abs(lab[:, :-1, 0] - lab[:, 1:, 0])[both].mean()) < p.edge_noise


def _shading_edges(image_bgr: np.ndarray, foreground: np.ndarray, p: SegmentationParams) -> np.ndarray:
    """Canny edges lying ``edge_inset`` px inside the foreground: seams between objects, not silhouettes."""
    edges = cv2.Canny(cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY), p.canny_low, p.canny_high).astype(bool)
    inset = np.ones((p.edge_inset, p.edge_inset), np.uint8)
    return edges & cv2.erode(foreground.astype(np.uint8), inset).astype(bool)


def _junctions(foreground: np.ndarray, p: SegmentationParams) -> np.ndarray:
    """Rim pixels (within ``edge_inset`` of the border, where edges are not looked for) at concave turns of the
    grey foreground's silhouette: where a seam between two grey objects meets the outline (a T-junction), the
    rim's anti-aliased pixels would link their regions. A disc of ``junction_radius`` around a rim pixel of a
    straight or convex silhouette is at most 0.62 foreground (radius 7, 1 px inside); at a junction more
    (``junction_share``). A coloured neighbour is not part of it: a grey cone's lit halves stay linked where its
    base meets a red cube's."""
    out = np.zeros(foreground.shape, dtype=bool)
    ys, xs = np.nonzero(foreground.any(axis=1))[0], np.nonzero(foreground.any(axis=0))[0]
    if not len(ys):
        return out
    pad = p.junction_radius + p.edge_inset  # beyond the window there is no foreground: the same sums
    win = (slice(max(ys[0] - pad, 0), ys[-1] + pad + 1), slice(max(xs[0] - pad, 0), xs[-1] + pad + 1))
    fore = foreground[win].astype(np.uint8)
    inner = cv2.erode(fore, np.ones((p.edge_inset, p.edge_inset), np.uint8)).astype(bool)
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * p.junction_radius + 1,) * 2).astype(np.float32)
    share = cv2.filter2D(fore.astype(np.float32), -1, disc / disc.sum(), borderType=cv2.BORDER_CONSTANT)
    out[win] = foreground[win] & ~inner & (share > p.junction_share)
    return out


def _flat_faces(lab: np.ndarray, steps: _Steps, grey: np.ndarray, kernel: np.ndarray,
                p: SegmentationParams) -> np.ndarray:
    """Label map (-1 elsewhere) of the grey foreground's flat faces: connected pixels each within ``flat_step``
    of its four neighbours, ``min_region`` pixels or more, and not a shading band: a thin flat region whose rim
    inside the grey foreground is mostly a smooth continuation into shaded pixels (the flat bands of a cone's
    highlight or a ball's shading fade into the rest of the cone or ball; a cube's faces meet outlines or other
    faces, and are wider, since a face partly hidden by a ball of its grey fades into the ball too)."""
    h, w = grey.shape
    flat = grey & (steps.largest() < p.flat_step**2)
    shaded = cv2.morphologyEx((grey & ~flat).astype(np.uint8), cv2.MORPH_OPEN, kernel).astype(bool)
    n, comp, stats, _ = cv2.connectedComponentsWithStats(flat.astype(np.uint8), connectivity=4)
    faces = np.full(grey.shape, -1, np.int32)
    ring_kernel = np.ones((3, 3), np.uint8)
    for k in np.flatnonzero(stats[:, cv2.CC_STAT_AREA] >= p.min_region):
        if k == 0:
            continue
        x, y, bw, bh = stats[k, :4]
        y0, y1, x0, x1 = max(y - 2, 0), min(y + bh + 2, h), max(x - 2, 0), min(x + bw + 2, w)
        m = comp[y0:y1, x0:x1] == k
        ring = cv2.dilate(m.astype(np.uint8), ring_kernel).astype(bool) & ~m
        colour = lab[y0:y1, x0:x1][m].mean(axis=0)
        close = _square_distance(lab[y0:y1, x0:x1], colour) < p.color_step**2
        smooth = ring & shaded[y0:y1, x0:x1] & close
        thin = cv2.distanceTransform(m.astype(np.uint8), cv2.DIST_L2, 3).max() < p.band_width
        if not thin or smooth.sum() < p.face_smooth * (ring & grey[y0:y1, x0:x1]).sum():
            faces[y0:y1, x0:x1][m] = k
    return faces


def _hue_angle(u: np.ndarray, v: np.ndarray, grey: float) -> float:
    """Angle between two regions' mean (a, b) chroma; 0 between grey regions, 180 between grey and colour."""
    nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    if nu < grey or nv < grey:
        return 0.0 if nu < grey and nv < grey else 180.0
    cos = float(np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v) + 1e-6))
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def _hull_cover(region: _Crop, foreground: np.ndarray) -> float:
    """Share of the region's convex hull that is foreground."""
    hull = cv2.convexHull(cv2.findNonZero(region.mask.astype(np.uint8)))
    inside = np.zeros(region.mask.shape, np.uint8)
    cv2.fillConvexPoly(inside, hull, 1)
    inside = inside.astype(bool)
    return float((inside & foreground[region.window()]).sum() / max(inside.sum(), 1))


def filter_boxes(segments: list[Segment], min_area: int, max_aspect: float) -> list[Segment]:
    """Drop specks and boxes with aspect ratio beyond ``1:max_aspect``."""
    kept = []
    for s in segments:
        _, _, w, h = s.box
        if s.area < min_area or max(w / max(h, 1), h / max(w, 1)) > max_aspect:
            continue
        kept.append(s)
    return kept


def _seam_step(a: np.ndarray, b: np.ndarray, lab: np.ndarray, reach: int = 3) -> float:
    """Median lightness step from ``b``'s pixels near ``a`` to the nearest pixel of ``a``: about 0 where an edge
    split one shaded object (a cone's highlight), the step between two objects' shading at a seam."""
    ys, xs = np.nonzero(a)
    y0, y1 = max(ys.min() - reach, 0), ys.max() + reach + 1
    x0, x1 = max(xs.min() - reach, 0), xs.max() + reach + 1
    sa, sb = a[y0:y1, x0:x1], b[y0:y1, x0:x1]
    dist, nearest = cv2.distanceTransformWithLabels((~sa).astype(np.uint8), cv2.DIST_L2, 3,
                                                    labelType=cv2.DIST_LABEL_PIXEL)
    near_b = sb & (dist <= reach)
    if not near_b.any():
        return 0.0
    ay, ax = np.nonzero(sa)
    L = lab[y0:y1, x0:x1, 0]
    return float(np.median(np.abs(L[near_b] - L[ay, ax][nearest[near_b] - 1])))


@dataclass(frozen=True)
class _Crop:
    """A region's pixels: a mask over the window of the picture whose top left corner is ``(y0, x0)``."""

    y0: int
    x0: int
    mask: np.ndarray  # bool

    def window(self, pad: int = 0, shape: tuple[int, ...] | None = None) -> tuple[slice, slice]:
        h, w = self.mask.shape
        y0, x0 = max(self.y0 - pad, 0), max(self.x0 - pad, 0)
        y1, x1 = self.y0 + h + pad, self.x0 + w + pad
        if shape is not None:
            y1, x1 = min(y1, shape[0]), min(x1, shape[1])
        return slice(y0, y1), slice(x0, x1)

    def full(self, shape: tuple[int, ...]) -> np.ndarray:
        out = np.zeros(shape[:2], dtype=bool)
        out[self.window()] = self.mask
        return out

    def union(self, other: _Crop) -> _Crop:
        y0, x0 = min(self.y0, other.y0), min(self.x0, other.x0)
        y1 = max(self.y0 + self.mask.shape[0], other.y0 + other.mask.shape[0])
        x1 = max(self.x0 + self.mask.shape[1], other.x0 + other.mask.shape[1])
        mask = np.zeros((y1 - y0, x1 - x0), dtype=bool)
        for c in (self, other):
            h, w = c.mask.shape
            mask[c.y0 - y0 : c.y0 - y0 + h, c.x0 - x0 : c.x0 - x0 + w] |= c.mask
        return _Crop(y0, x0, mask)

    def grown(self, kernel: np.ndarray, shape: tuple[int, ...]) -> _Crop:
        """The region dilated by ``kernel`` (clipped to the picture)."""
        r = kernel.shape[0] // 2
        ys, xs = self.window(r, shape)
        canvas = np.zeros((ys.stop - ys.start, xs.stop - xs.start), np.uint8)
        h, w = self.mask.shape
        canvas[self.y0 - ys.start : self.y0 - ys.start + h, self.x0 - xs.start : self.x0 - xs.start + w] = self.mask
        return _Crop(ys.start, xs.start, cv2.dilate(canvas, kernel).astype(bool))

    def meets(self, other: _Crop) -> bool:
        """Whether the two share a pixel."""
        y0, x0 = max(self.y0, other.y0), max(self.x0, other.x0)
        y1 = min(self.y0 + self.mask.shape[0], other.y0 + other.mask.shape[0])
        x1 = min(self.x0 + self.mask.shape[1], other.x0 + other.mask.shape[1])
        if y0 >= y1 or x0 >= x1:
            return False
        a = self.mask[y0 - self.y0 : y1 - self.y0, x0 - self.x0 : x1 - self.x0]
        b = other.mask[y0 - other.y0 : y1 - other.y0, x0 - other.x0 : x1 - other.x0]
        return bool((a & b).any())


def _edge_contact(a: _Crop, b: _Crop, kernel: np.ndarray, shape: tuple[int, ...], p: SegmentationParams) -> float:
    """Length of the straight seam along which two regions meet, in units of the smaller one's side (0 when the
    seam bends more than ``contact_bend`` px off its line): two faces of one box meet along an edge, a ball
    meets what it stands on or leans against along an arc."""
    grown = a.grown(kernel, shape)
    seam = grown.full(shape) & b.full(shape)
    ys, xs = np.nonzero(seam)
    if len(ys) < 3:
        return 0.0
    pts = np.stack([xs, ys], axis=1).astype(np.float64)
    spread = np.linalg.eigvalsh(np.cov(pts.T))
    if np.sqrt(max(spread[0], 0.0)) > p.contact_bend:
        return 0.0
    return float(len(ys) / np.sqrt(min(a.mask.sum(), b.mask.sum())))


def _adjacent(regions: dict[int, _Crop], kernel: np.ndarray, shape: tuple[int, ...]) -> dict[int, set[int]]:
    """Regions within the kernel's reach of one another (the outline gap bridged); a symmetric relation."""
    grown = {i: r.grown(kernel, shape) for i, r in regions.items()}
    out: dict[int, set[int]] = {i: set() for i in regions}
    keys = sorted(regions)
    for n, a in enumerate(keys):
        for b in keys[n + 1 :]:
            if grown[a].meets(regions[b]):
                out[a].add(b)
                out[b].add(a)
    return out


def segment_rgb(image_bgr: np.ndarray, params: SegmentationParams | None = None) -> list[Segment]:
    """Segment an 8-bit BGR image into objects; segments come ordered left to right by box centre."""
    p = params or SegmentationParams()
    labels, lab, flat, seams = _regions(image_bgr, p)
    shape = labels.shape
    windows = ndimage.find_objects(labels + 1)
    regions: dict[int, _Crop] = {}
    for i, window in enumerate(windows):
        if window is not None:
            mask = labels[window] == i
            if mask.sum() >= p.min_region:
                regions[i] = _Crop(window[0].start, window[1].start, mask)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * p.gap + 1, 2 * p.gap + 1))
    foreground = cv2.morphologyEx((labels >= 0).astype(np.uint8), cv2.MORPH_CLOSE, kernel).astype(bool)

    def mean_chroma(r: _Crop) -> np.ndarray:
        return lab[r.window()][r.mask][:, 1:].mean(axis=0) - 128.0

    chroma = {i: mean_chroma(r) for i, r in regions.items()}
    is_flat = {i: bool(flat[r.window()][r.mask].any()) for i, r in regions.items()}
    neighbours = _adjacent(regions, kernel, shape)
    cover_cache: dict[tuple[int, int], float] = {}
    seam_cache: dict[tuple[int, int], float] = {}
    contact_cache: dict[tuple[int, int], float] = {}

    def shaded_grey(i: int) -> bool:  # grey and not a flat face: a ball or a cone on a grey page
        return seams and p.seam_step > 0 and not is_flat[i] and float(np.linalg.norm(chroma[i])) < p.grey_chroma

    while True:
        best: tuple[float, int, int] | None = None
        for a in sorted(regions):
            for b in sorted(n for n in neighbours[a] if n > a):
                if is_flat[a] != is_flat[b] or _hue_angle(chroma[a], chroma[b], p.grey_chroma) > p.hue_degrees:
                    continue
                if shaded_grey(a) and shaded_grey(b):
                    if (a, b) not in seam_cache:
                        seam_cache[(a, b)] = _seam_step(regions[a].full(shape), regions[b].full(shape), lab)
                    if seam_cache[(a, b)] > p.seam_step:
                        continue
                if (a, b) not in cover_cache:
                    cover_cache[(a, b)] = _hull_cover(regions[a].union(regions[b]), foreground)
                score = cover_cache[(a, b)]
                if p.contact > 0 and p.contact_cover <= score < p.cover:
                    if (a, b) not in contact_cache:
                        contact_cache[(a, b)] = _edge_contact(regions[a], regions[b], kernel, shape, p)
                    if contact_cache[(a, b)] >= p.contact:
                        score = p.cover  # faces along an edge: one object, a face hidden or table-white
                if best is None or score > best[0]:
                    best = (score, a, b)
        if best is None or best[0] < p.cover:
            break
        _, a, b = best
        regions[a] = regions[a].union(regions.pop(b))
        for n in neighbours.pop(b):
            neighbours[n].discard(b)
            if n != a:
                neighbours[n].add(a)
                neighbours[a].add(n)
        neighbours[a].discard(a)
        chroma[a] = mean_chroma(regions[a])
        cover_cache = {k: v for k, v in cover_cache.items() if a not in k and b not in k}
        seam_cache = {k: v for k, v in seam_cache.items() if a not in k and b not in k}
        contact_cache = {k: v for k, v in contact_cache.items() if a not in k and b not in k}
    # Give each object back its black outline: dark pixels within the gap of its faces.
    dark = _channel_max(image_bgr) < 255 * max(p.value, 0.25)
    segments = []
    for r in regions.values():
        g = r.grown(kernel, shape)
        full = r.full(shape)
        full[g.window()] |= g.mask & dark[g.window()]
        ys, xs = np.nonzero(full[g.window()])  # the grown window holds every pixel of the segment
        ys, xs = ys + g.y0, xs + g.x0
        box = (int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1))
        segments.append(Segment(box=box, mask=full))
    segments = filter_boxes(segments, p.min_area, p.max_aspect)
    return sorted(segments, key=lambda s: (s.box[0] + s.box[2] / 2, s.box[1]))


def oracle_segments(scene: Scene, image_bgr: np.ndarray | None = None, params: SegmentationParams | None = None,
                    match_iou: float = 0.5, auto: list[Segment] | None = None) -> list[Segment]:  # fmt: skip
    """The annotated boxes as segments, in annotation order.

    The box is the annotation's; the pixels inside it that belong to the object (which the colour histogram and
    HOG read) come from the automatic segment matching the box, clipped to it, when there is one (IoU ≥
    ``match_iou``), else the whole box. Without the image, every mask is the whole box. ``auto`` gives the
    automatic segments when they are already known (RGB-D scenes, whose 3D boxes the oracle segments keep).
    """
    from lsp_torch.perception.boxes import match_boxes

    if auto is None:
        auto = segment_rgb(image_bgr, params) if image_bgr is not None else []
    matched = match_boxes([o.bbox for o in scene.objects], [s.box for s in auto], match_iou)
    h_img, w_img = (image_bgr.shape[:2] if image_bgr is not None else (scene.height, scene.width))
    segs = []
    for i, obj in enumerate(scene.objects):
        x, y, w, h = obj.bbox
        box = np.zeros((h_img, w_img), dtype=bool)
        box[max(y, 0) : y + h, max(x, 0) : x + w] = True
        mask = box
        box3d = None
        if i in matched and auto[matched[i]].mask is not None:
            clipped = auto[matched[i]].mask & box
            if clipped.any():
                mask = clipped
        if i in matched:
            box3d = auto[matched[i]].box3d
        segs.append(Segment(box=(x, y, w, h), mask=mask, source=obj.id, box3d=box3d))
    return segs
