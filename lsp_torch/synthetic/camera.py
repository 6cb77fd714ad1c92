"""The pinhole camera of the synthetic scenes and the world frame it looks at.

World frame: the table top is the plane ``y = 0``, ``x`` points right and ``z`` away from the camera (the
viewer's perspective, which is the one spatial language uses here). Camera frame: OpenCV's (``x`` right, ``y``
down, ``z`` forward), which is what depth images, intrinsics and skeleton joints are given in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Camera", "look_at"]


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``[3, 3]`` rotation whose rows are the camera axes (x right, y down, z forward) in world coordinates."""
    forward = target - eye
    forward = forward / np.linalg.norm(forward)
    right = -np.cross(forward, np.array([0.0, 1.0, 0.0]))
    right = right / np.linalg.norm(right)
    down = np.cross(right, forward)  # the world frame is left-handed (y up, z away), the camera's right-handed
    return np.stack([right, down, forward])


@dataclass(frozen=True)
class Camera:
    """Intrinsics (pixels) and pose; ``rotation`` maps world vectors to camera vectors."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    position: tuple[float, float, float]  # camera centre in world coordinates (metres)
    rotation: tuple[tuple[float, ...], ...]  # rows: camera axes in world coordinates

    @classmethod
    def looking_at(cls, width: int, height: int, focal: float, eye: tuple[float, float, float],
                   target: tuple[float, float, float]) -> Camera:  # fmt: skip
        rot = look_at(np.asarray(eye, float), np.asarray(target, float))
        return cls(width, height, focal, focal, (width - 1) / 2, (height - 1) / 2, tuple(eye),
                   tuple(tuple(float(v) for v in row) for row in rot))  # fmt: skip

    @property
    def R(self) -> np.ndarray:  # noqa: N802 (the usual name)
        return np.asarray(self.rotation, dtype=np.float64)

    @property
    def t(self) -> np.ndarray:
        return np.asarray(self.position, dtype=np.float64)

    def world_to_camera(self, p: np.ndarray) -> np.ndarray:
        """``[..., 3]`` world points in camera coordinates."""
        return (np.asarray(p, float) - self.t) @ self.R.T

    def project(self, p_cam: np.ndarray) -> np.ndarray:
        """``[..., 2]`` pixel coordinates of camera-frame points."""
        p = np.asarray(p_cam, float)
        return np.stack([self.fx * p[..., 0] / p[..., 2] + self.cx, self.fy * p[..., 1] / p[..., 2] + self.cy], -1)

    def ray_directions(self) -> np.ndarray:
        """``[H*W, 3]`` unit world directions of the pixel rays, row-major."""
        u, v = np.meshgrid(np.arange(self.width, dtype=np.float64), np.arange(self.height, dtype=np.float64))
        d = np.stack([(u - self.cx) / self.fx, (v - self.cy) / self.fy, np.ones_like(u)], -1).reshape(-1, 3)
        d = d @ self.R  # camera -> world
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def intrinsics(self) -> dict[str, float]:
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy}

    def as_dict(self) -> dict:
        pose = {"rotation": [list(r) for r in self.rotation], "position": list(self.position)}
        return {**self.intrinsics(), "width": self.width, "height": self.height, "depth_scale": 0.001,
                "world_to_camera": pose}  # fmt: skip
