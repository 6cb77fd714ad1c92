"""Segments' boxes drawn on a picture: the chosen ones green, landmarks or the target blue, the others grey."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

__all__ = ["draw_boxes"]

GREEN, BLUE, GREY = (0, 200, 0), (255, 80, 0), (160, 160, 160)  # BGR


def draw_boxes(image_bgr: np.ndarray, boxes: Sequence[Sequence[int]], chosen: Sequence[int],
               marked: Sequence[int] = ()) -> np.ndarray:  # fmt: skip
    """A copy of the picture (BGR) with each box numbered by its segment index."""
    img = image_bgr.copy()
    for i, (x, y, w, h) in enumerate(boxes):
        colour, thick = GREY, 1
        if i in marked:
            colour, thick = BLUE, 2
        if i in chosen:
            colour, thick = GREEN, 3
        cv2.rectangle(img, (int(x), int(y)), (int(x + w - 1), int(y + h - 1)), colour, thick)
        cv2.putText(img, str(i), (int(x) + 3, int(y) + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv2.LINE_AA)
    return img
