"""The pointing gesture of section VI-B: the ray from the elbow through the hand, cast in 3D against the
segments' boxes; an object is pointed at when the ray hits its box in more than ``min_frames`` consecutive
frames."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ray_box_distances", "frame_hits", "pointed_segment", "pointing_trace", "PointingTrace", "smooth_joints",
           "MIN_FRAMES"]

MIN_FRAMES = 15
SMOOTHING = 3


def ray_box_distances(origin: np.ndarray, direction: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``[T, E]`` distance along each ray (``[T, 3]``, from ``origin`` forwards) to each box ``[E, 3]``; inf
    where the ray misses (slab test)."""
    o, d = origin[:, None, :], direction[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo[None] - o) / d, (hi[None] - o) / d
    tmin = np.nan_to_num(np.minimum(t1, t2), nan=-np.inf).max(-1)
    tmax = np.nan_to_num(np.maximum(t1, t2), nan=np.inf).min(-1)
    hit = (tmax >= np.maximum(tmin, 0.0)) & (tmax > 0)
    return np.where(hit, np.maximum(tmin, 0.0), np.inf)


def frame_hits(elbow: np.ndarray, hand: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``[T]`` the box each frame's elbow-hand ray hits first beyond the hand (-1 for none)."""
    if len(lo) == 0:
        return np.full(len(hand), -1)
    direction = hand - elbow
    direction = direction / np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-9)
    dist = ray_box_distances(hand, direction, lo, hi)
    first = dist.argmin(1)
    return np.where(np.isfinite(dist.min(1)), first, -1)


def smooth_joints(joints: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average over ``window`` frames (the smoothing a skeleton tracker applies)."""
    if window <= 1 or len(joints) < window:
        return joints
    kernel = np.ones(window) / window
    pad = np.pad(joints, ((window // 2, window - 1 - window // 2), (0, 0)), mode="edge")
    return np.stack([np.convolve(pad[:, k], kernel, mode="valid") for k in range(joints.shape[1])], 1)


@dataclass
class PointingTrace:
    """Per frame the box hit (-1 for none); the frame at which the rule fired and the box it picked."""

    hits: np.ndarray
    fired_at: int | None
    segment: int | None


def pointing_trace(elbow: np.ndarray, hand: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                   min_frames: int = MIN_FRAMES, smoothing: int = SMOOTHING) -> PointingTrace:  # fmt: skip
    """The first box the ray stays on for more than ``min_frames`` consecutive frames, with the per-frame hits.

    Joints and boxes must be in one frame (the table frame of ``rgbd.py`` for segments); joints are smoothed
    over ``smoothing`` frames first."""
    elbow = smooth_joints(np.asarray(elbow, float), smoothing)
    hand = smooth_joints(np.asarray(hand, float), smoothing)
    hits = frame_hits(elbow, hand, np.asarray(lo, float), np.asarray(hi, float))
    run, last = 0, -1
    for f, h in enumerate(hits):
        run = run + 1 if h == last else 1
        last = h
        if h >= 0 and run > min_frames:
            return PointingTrace(hits, f, int(h))
    return PointingTrace(hits, None, None)


def pointed_segment(elbow: np.ndarray, hand: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                    min_frames: int = MIN_FRAMES, smoothing: int = SMOOTHING) -> int | None:  # fmt: skip
    """The box picked by the rule of :func:`pointing_trace`, else None."""
    return pointing_trace(elbow, hand, lo, hi, min_frames, smoothing).segment
