"""Pointing gestures as skeleton tracks: right elbow and hand joints, in camera coordinates, per frame.

The person stands across the table. A track raises the arm from rest, holds it on the target for a while
(with tracker jitter on every joint and a slow drift of the aim) and lowers it again; a share of tracks never
holds long enough (the arm sweeps over objects without dwelling), which the 15-frame rule must ignore.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsp_torch.synthetic.camera import Camera

__all__ = ["TrackSettings", "Track", "pointing_track", "user_position"]


@dataclass(frozen=True)
class TrackSettings:
    """Gesture settings (``generator.tracks``)."""

    frames: int = 40
    dwell: tuple[int, int] = (20, 30)  # frames held on the target
    short_dwell: tuple[int, int] = (4, 12)  # frames held per object in a track that never dwells
    no_dwell_share: float = 0.05
    joint_noise: float = 0.002  # metres, per joint and frame
    aim_drift: float = 0.002  # metres, random walk of the aim point per frame
    user_z: tuple[float, float] = (1.15, 1.3)  # where the person stands (world z; the table ends at 1.05)
    shoulder_height: float = 0.62  # above the table top


@dataclass
class Track:
    elbow: np.ndarray  # [T, 3] camera coordinates, metres
    hand: np.ndarray  # [T, 3]
    target: str | None  # the object held for the dwell (None for a track that never dwells)


def user_position(rng: np.random.Generator, s: TrackSettings) -> np.ndarray:
    """The right shoulder of a person standing across the table, facing the camera (world frame)."""
    return np.array([rng.uniform(-0.25, 0.25) - 0.18, s.shoulder_height, rng.uniform(*s.user_z)])


def _arm(shoulder: np.ndarray, aim: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and hand of a straight arm from the shoulder towards ``aim`` (world)."""
    u = aim - shoulder
    u = u / np.linalg.norm(u)
    elbow = shoulder + 0.30 * u
    return elbow, elbow + 0.27 * u


def pointing_track(rng: np.random.Generator, s: TrackSettings, cam: Camera, shoulder: np.ndarray,
                   aims: dict[str, np.ndarray], target: str | None) -> Track:  # fmt: skip
    """A track pointing at ``aims[target]``; with ``target=None``, one that visits objects only briefly."""
    rest = shoulder + np.array([0.05, -0.6, -0.1])  # arm hanging: the ray goes to the floor
    plan: list[np.ndarray] = []
    if target is not None:
        dwell = int(rng.integers(s.dwell[0], s.dwell[1] + 1))
        rise = max(2, (s.frames - dwell) // 2)
        goal = aims[target]
        drift = np.cumsum(rng.normal(0, s.aim_drift, (dwell, 3)), axis=0) * np.array([1, 0.3, 1])
        drift -= drift.mean(0)
        plan += [rest + (goal - rest) * (k + 1) / rise for k in range(rise)]
        plan += list(goal + drift)
    else:
        ids = list(aims)
        rng.shuffle(ids)
        for oid in ids[: max(1, min(3, len(ids)))]:
            plan += [aims[oid]] * int(rng.integers(s.short_dwell[0], s.short_dwell[1] + 1))
            plan += [aims[oid] + np.array([0.0, 0.25, 0.0])] * 3  # lift between objects
    while len(plan) < s.frames:
        plan.append(rest)
    plan = plan[: s.frames] if target is None else plan
    elbows, hands = zip(*(_arm(shoulder, a) for a in plan), strict=True)
    elbow = np.array(elbows) + rng.normal(0, s.joint_noise, (len(plan), 3))
    hand = np.array(hands) + rng.normal(0, s.joint_noise, (len(plan), 3))
    return Track(cam.world_to_camera(elbow), cam.world_to_camera(hand), target)
