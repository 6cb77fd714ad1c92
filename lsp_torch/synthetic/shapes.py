"""Solid primitives and their vectorised ray intersections, and the objects built from them.

Every object stands on its support with its local origin at the centre of its base and is turned about the
vertical axis by ``yaw``. Rays are intersected in the object's local frame: a box by slabs, a cylinder by its
side and top cap, a bowl as the lower half of a hollow sphere (outside seen from the side, inside from above), a
sphere whole, and a cone by its side (its base stands on the support and is never seen).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Primitive", "Hit", "intersect", "object_primitives", "CATEGORY_SHAPES", "DEFAULT_CATEGORIES"]

INF = np.inf


@dataclass(frozen=True)
class Primitive:
    """``kind`` is box (``size`` = half extents), cylinder (radius, height), bowl (radius), sphere (radius) or
    cone (base radius, height); ``offset`` is the
    local position of its base centre; ``shade`` darkens its top (the inside of a mug, a bottle's cap)."""

    kind: str
    size: tuple[float, ...]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    top_shade: float = 1.0


@dataclass
class Hit:
    """Per ray: distance (inf on a miss), unit normal in the local frame, and an albedo factor."""

    t: np.ndarray
    normal: np.ndarray
    shade: np.ndarray


def _box(o: np.ndarray, d: np.ndarray, half: tuple[float, ...], p: Primitive) -> Hit:
    hx, hy, hz = half
    lo = np.array([-hx, 0.0, -hz])
    hi = np.array([hx, 2 * hy, hz])
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1, t2 = (lo - o) * inv, (hi - o) * inv
    tmin3, tmax3 = np.minimum(t1, t2), np.maximum(t1, t2)
    tmin3 = np.nan_to_num(tmin3, nan=-INF)
    tmax3 = np.nan_to_num(tmax3, nan=INF)
    tmin, tmax = tmin3.max(1), tmax3.min(1)
    axis = tmin3.argmax(1)
    ok = (tmax >= tmin) & (tmin > 1e-6)
    t = np.where(ok, tmin, INF)
    normal = np.zeros_like(o)
    normal[np.arange(len(o)), axis] = -np.sign(d[np.arange(len(o)), axis])
    shade = np.where(axis == 1, p.top_shade, 1.0)
    return Hit(t, normal, shade)


def _cylinder(o: np.ndarray, d: np.ndarray, size: tuple[float, ...], p: Primitive) -> Hit:
    r, h = size
    a = d[:, 0] ** 2 + d[:, 2] ** 2
    b = 2 * (o[:, 0] * d[:, 0] + o[:, 2] * d[:, 2])
    c = o[:, 0] ** 2 + o[:, 2] ** 2 - r * r
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        ts = (-b - np.sqrt(disc)) / (2 * a)
        y = o[:, 1] + ts * d[:, 1]
        side_ok = (disc >= 0) & (ts > 1e-6) & (y >= 0) & (y <= h)
        t_side = np.where(side_ok, ts, INF)
        tc = (h - o[:, 1]) / d[:, 1]
        xc, zc = o[:, 0] + tc * d[:, 0], o[:, 2] + tc * d[:, 2]
        cap_ok = (tc > 1e-6) & (xc * xc + zc * zc <= r * r) & (d[:, 1] < 0)
    t_cap = np.where(cap_ok, tc, INF)
    top = t_cap < t_side
    t = np.minimum(t_side, t_cap)
    pts = o + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    normal = np.stack([pts[:, 0] / r, np.zeros(len(o)), pts[:, 2] / r], 1)
    normal[top] = (0.0, 1.0, 0.0)
    return Hit(t, normal, np.where(top, p.top_shade, 1.0))


def _bowl(o: np.ndarray, d: np.ndarray, size: tuple[float, ...], p: Primitive) -> Hit:
    (r,) = size
    centre = np.array([0.0, r, 0.0])
    oc = o - centre
    b = (oc * d).sum(1)
    c = (oc * oc).sum(1) - r * r
    disc = b * b - c
    sq = np.sqrt(np.clip(disc, 0, None))
    t1, t2 = -b - sq, -b + sq
    y1, y2 = o[:, 1] + t1 * d[:, 1], o[:, 1] + t2 * d[:, 1]
    outer = (disc >= 0) & (t1 > 1e-6) & (y1 <= r)
    inner = (disc >= 0) & ~outer & (t2 > 1e-6) & (y2 <= r)
    t = np.where(outer, t1, np.where(inner, t2, INF))
    pts = oc + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    normal = pts / r
    normal[inner] *= -1
    return Hit(t, normal, np.where(inner, 0.8, 1.0))


def _sphere(o: np.ndarray, d: np.ndarray, size: tuple[float, ...], p: Primitive) -> Hit:
    (r,) = size
    oc = o - np.array([0.0, r, 0.0])
    b = (oc * d).sum(1) / (d * d).sum(1)
    c = ((oc * oc).sum(1) - r * r) / (d * d).sum(1)
    disc = b * b - c
    t = -b - np.sqrt(np.clip(disc, 0, None))
    t = np.where((disc >= 0) & (t > 1e-6), t, INF)
    normal = (oc + np.where(np.isfinite(t), t, 0.0)[:, None] * d) / r
    return Hit(t, normal, np.ones(len(o)))


def _cone(o: np.ndarray, d: np.ndarray, size: tuple[float, ...], p: Primitive) -> Hit:
    r, h = size
    k2 = (r / h) ** 2
    below_apex = h - o[:, 1]  # x² + z² = k² (h - y)² on the side
    a = d[:, 0] ** 2 + d[:, 2] ** 2 - k2 * d[:, 1] ** 2
    b = 2 * (o[:, 0] * d[:, 0] + o[:, 2] * d[:, 2] + k2 * below_apex * d[:, 1])
    c = o[:, 0] ** 2 + o[:, 2] ** 2 - k2 * below_apex**2
    disc = b * b - 4 * a * c
    t = np.full(len(o), INF)
    with np.errstate(invalid="ignore", divide="ignore"):
        sq = np.sqrt(np.clip(disc, 0, None))
        for root in ((-b - sq) / (2 * a), (-b + sq) / (2 * a)):
            y = o[:, 1] + root * d[:, 1]
            ok = (disc >= 0) & (root > 1e-6) & (y >= 0) & (y <= h) & (root < t)
            t = np.where(ok, root, t)
    pts = o + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    normal = np.stack([pts[:, 0], k2 * (h - pts[:, 1]), pts[:, 2]], 1)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    return Hit(t, normal, np.ones(len(o)))


_INTERSECT = {"box": _box, "cylinder": _cylinder, "bowl": _bowl, "sphere": _sphere, "cone": _cone}


def intersect(prims: list[Primitive], origin: np.ndarray, dirs: np.ndarray, position: np.ndarray,
              yaw: float) -> Hit:  # fmt: skip
    """The nearest hit of world rays (``origin`` [3] or [N, 3], ``dirs`` [N, 3]) on one object's primitives;
    normals come back in world coordinates."""
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # local -> world
    o_local = (np.broadcast_to(origin, dirs.shape) - position) @ rot
    d_local = dirs @ rot
    best = Hit(np.full(len(dirs), INF), np.zeros_like(dirs), np.ones(len(dirs)))
    for p in prims:
        hit = _INTERSECT[p.kind](o_local - np.asarray(p.offset), d_local, p.size, p)
        closer = hit.t < best.t
        best.t = np.where(closer, hit.t, best.t)
        best.normal[closer] = hit.normal[closer]
        best.shade = np.where(closer, hit.shade, best.shade)
    best.normal = best.normal @ rot.T
    return best


#: Base dimensions of the categories at size "large" (metres); "small" scales them (``SceneSettings``).
CATEGORY_SHAPES: dict[str, dict[str, float]] = {
    "mug": {"radius": 0.045, "height": 0.10},
    "book": {"width": 0.17, "depth": 0.23, "height": 0.035},
    "bowl": {"radius": 0.085},
    "can": {"radius": 0.034, "height": 0.125},
    "box": {"width": 0.13, "depth": 0.11, "height": 0.11},
    "bottle": {"radius": 0.037, "height": 0.25},
    # GRE3D3's balls and cubes, Stars2's cones: not in the default palette (data=synthetic_rgb_gre3d, _stars2)
    "ball": {"radius": 0.05},
    "cube": {"width": 0.10},
    "cone": {"radius": 0.05, "height": 0.12},
}
#: The default corpus' categories (the ones above them are added by data configs).
DEFAULT_CATEGORIES = ("mug", "book", "bowl", "can", "box", "bottle")


def object_primitives(category: str, scale: float) -> tuple[list[Primitive], tuple[float, float, float]]:
    """The primitives of an object and its local half extents ``(hx, height, hz)`` before yaw."""
    s = CATEGORY_SHAPES[category]
    if category == "mug":
        r, h = s["radius"] * scale, s["height"] * scale
        handle = Primitive("box", (0.014 * scale, 0.3 * h, 0.006 * scale), (r + 0.01 * scale, 0.2 * h, 0.0))
        return [Primitive("cylinder", (r, h), top_shade=0.35), handle], (r + 0.024 * scale, h, r)
    if category in ("book", "box"):
        hx, hz, h = s["width"] * scale / 2, s["depth"] * scale / 2, s["height"] * (scale if category == "box" else 1.0)
        return [Primitive("box", (hx, h / 2, hz))], (hx, h, hz)
    if category == "bowl":
        r = s["radius"] * scale
        return [Primitive("bowl", (r,))], (r, r, r)
    if category == "can":
        r, h = s["radius"] * scale, s["height"] * scale
        return [Primitive("cylinder", (r, h), top_shade=0.75)], (r, h, r)
    if category == "bottle":
        r, h = s["radius"] * scale, s["height"] * scale
        body, neck = 0.62 * h, 0.38 * h
        neck_prim = Primitive("cylinder", (0.36 * r, neck), (0.0, body, 0.0), 0.5)
        return [Primitive("cylinder", (r, body)), neck_prim], (r, h, r)
    if category == "ball":
        r = s["radius"] * scale
        return [Primitive("sphere", (r,))], (r, 2 * r, r)
    if category == "cube":
        half = s["width"] * scale / 2
        return [Primitive("box", (half, half, half))], (half, 2 * half, half)
    if category == "cone":
        r, h = s["radius"] * scale, s["height"] * scale
        return [Primitive("cone", (r, h))], (r, h, r)
    raise ValueError(f"unknown object category {category!r}; known: {sorted(CATEGORY_SHAPES)}")
