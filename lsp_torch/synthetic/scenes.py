"""Seeded tabletop layouts: objects of several categories, colours and sizes placed without collisions, some
stacked, and the spatial relations that hold between them, computed from geometry.

Relations are read from the viewer's perspective in the world frame of ``camera.py`` and name the same
relations as the GRE3D3 annotation (``on-top-of``, ``in-front-of``, ``next-to``) plus ``left-of``, ``right-of``
and ``behind``, which GRE3D3 derives from boxes but a 3D scene can state exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lsp_torch.synthetic.shapes import DEFAULT_CATEGORIES, Primitive, object_primitives

__all__ = ["SceneSettings", "PlacedObject", "Layout", "sample_layout", "make_pencil", "relations", "COLORS",
           "RELATIONS"]

#: Albedo of each colour name (linear RGB in [0, 1]).
COLORS: dict[str, tuple[float, float, float]] = {
    "red": (0.78, 0.08, 0.08),
    "green": (0.10, 0.60, 0.18),
    "blue": (0.10, 0.22, 0.82),
    "yellow": (0.92, 0.80, 0.08),
    "orange": (0.96, 0.42, 0.04),
    "purple": (0.48, 0.14, 0.62),
    "grey": (0.42, 0.42, 0.42),  # not in the default palette: the hard cases of grey or white on a white table
    "white": (0.86, 0.86, 0.84),
}
DEFAULT_COLORS = ("red", "green", "blue", "yellow", "orange", "purple")
RELATIONS = ("on-top-of", "left-of", "right-of", "in-front-of", "behind", "next-to")
SUPPORTS = ("book", "box", "cube")  # what things can be stacked on
STACKABLE = ("mug", "book", "can", "bowl", "box", "ball", "cube", "cone")  # of them, those among the scene's


@dataclass(frozen=True)
class SceneSettings:
    """What a scene may hold (``conf/data/synthetic.yaml``, ``generator.scene``)."""

    categories: tuple[str, ...] = DEFAULT_CATEGORIES
    colors: tuple[str, ...] = DEFAULT_COLORS
    sizes: dict[str, float] = field(default_factory=lambda: {"small": 0.68, "large": 1.0})
    min_objects: int = 3
    max_objects: int = 6
    stack_share: float = 0.35  # chance that a scene gets a stacked object (when it has a support)
    same_colour_stacks: float = 0.0  # chance a stacked object takes its support's colour (a hard case)
    clutter_share: float = 0.3  # chance of a pencil on the table (no object: the aspect-ratio filter's case)
    area_x: tuple[float, float] = (-0.27, 0.27)  # where objects stand (metres, world frame)
    area_z: tuple[float, float] = (0.06, 0.62)
    gap: float = 0.025  # minimum free space between footprints
    next_to: float = 0.09  # footprints closer than this are next to each other


@dataclass
class PlacedObject:
    """An object in a layout: what it is, where it stands, and its world bounding box."""

    id: str
    category: str
    color: str
    size: str
    position: np.ndarray  # base centre, world
    yaw: float
    primitives: list[Primitive]
    half: tuple[float, float, float]  # half extents x, z and height (after yaw, axis-aligned)
    support: str | None = None  # id of the object it stands on

    @property
    def box_min(self) -> np.ndarray:
        return self.position + np.array([-self.half[0], 0.0, -self.half[2]])

    @property
    def box_max(self) -> np.ndarray:
        return self.position + np.array([self.half[0], self.half[1], self.half[2]])

    @property
    def box3d(self) -> list[list[float]]:
        return [[round(float(v), 4) for v in self.box_min], [round(float(v), 4) for v in self.box_max]]


@dataclass
class Layout:
    objects: list[PlacedObject]
    clutter: list[PlacedObject]


def _yawed_half(hx: float, hz: float, yaw: float) -> tuple[float, float]:
    c, s = abs(np.cos(yaw)), abs(np.sin(yaw))
    return hx * c + hz * s, hx * s + hz * c


def _footprint_gap(a: PlacedObject, b: PlacedObject) -> float:
    """Free distance between two footprints (negative when they overlap)."""
    dx = abs(a.position[0] - b.position[0]) - a.half[0] - b.half[0]
    dz = abs(a.position[2] - b.position[2]) - a.half[2] - b.half[2]
    return float(max(dx, dz))


def _make(rng: np.random.Generator, s: SceneSettings, category: str, color: str, size: str) -> PlacedObject:
    scale = s.sizes[size] * rng.uniform(0.95, 1.05)
    prims, (hx, h, hz) = object_primitives(category, scale)
    yaw = float(rng.uniform(-0.6, 0.6)) if category in ("mug", "book", "box", "cube") else 0.0
    if category == "mug":
        yaw += float(rng.choice([0.0, np.pi]))  # handle to the right or to the left
    hx2, hz2 = _yawed_half(hx, hz, yaw) if category != "mug" else (hx, hx)
    return PlacedObject("", category, color, size, np.zeros(3), yaw, prims, (hx2, h, hz2))


def sample_layout(rng: np.random.Generator, s: SceneSettings) -> Layout:
    """A collision-free layout; ids run left to right by the centre of the 3D box, as in GRE3D3."""
    n = int(rng.integers(s.min_objects, s.max_objects + 1))
    placed: list[PlacedObject] = []
    for _ in range(n):
        for _attempt in range(40):
            category, color = str(rng.choice(s.categories)), str(rng.choice(s.colors))
            obj = _make(rng, s, category, color, str(rng.choice(list(s.sizes))))
            x = rng.uniform(s.area_x[0] + obj.half[0], s.area_x[1] - obj.half[0])
            z = rng.uniform(s.area_z[0] + obj.half[2], s.area_z[1] - obj.half[2])
            obj.position = np.array([x, 0.0, z])
            if all(_footprint_gap(obj, p) >= s.gap for p in placed):
                placed.append(obj)
                break
    supports = [p for p in placed if p.category in SUPPORTS]
    stackable = [c for c in STACKABLE if c in s.categories]
    if supports and stackable and rng.random() < s.stack_share:
        base = supports[int(rng.integers(len(supports)))]
        for _attempt in range(20):
            top = _make(rng, s, str(rng.choice(stackable)), str(rng.choice(s.colors)), "small")
            same = s.same_colour_stacks > 0 and rng.random() < s.same_colour_stacks  # no draw when off: corpora stay
            if same:
                top.color = base.color
            elif top.color == base.color:
                continue
            if top.half[0] > base.half[0] * 1.1 or top.half[2] > base.half[2] * 1.1:
                continue  # overhangs fall off
            slack = np.array([base.half[0] - top.half[0], base.half[2] - top.half[2]]).clip(0, None) * 0.5
            top.position = base.position + np.array([rng.uniform(-slack[0], slack[0]), base.half[1],
                                                     rng.uniform(-slack[1], slack[1])])  # fmt: skip
            placed.append(top)
            top.support = base  # type: ignore[assignment]  # becomes the base's id once ids are given
            break
    placed.sort(key=lambda p: (float(p.position[0]), float(p.position[2])))
    for i, p in enumerate(placed):
        p.id = f"o{i}"
    for p in placed:
        if isinstance(p.support, PlacedObject):
            p.support = p.support.id
    clutter = []
    if rng.random() < s.clutter_share:
        pencil = make_pencil(0.0, 0.0)
        for _attempt in range(30):
            pencil.position = np.array([rng.uniform(s.area_x[0] + 0.12, s.area_x[1] - 0.12), 0.0,
                                        rng.uniform(s.area_z[0], s.area_z[1])])  # fmt: skip
            if all(_footprint_gap(pencil, p) >= s.gap for p in placed):
                clutter.append(pencil)
                break
    return Layout(placed, clutter)


def make_pencil(x: float, z: float) -> PlacedObject:
    """A marker pen lying along the table's x axis: 24 cm by 1.4 cm, a box of aspect ratio beyond 1:10."""
    return PlacedObject("pencil", "pencil", "yellow", "small", np.array([x, 0.0, z]), 0.0,
                        [Primitive("box", (0.12, 0.007, 0.007))], (0.12, 0.014, 0.007))  # fmt: skip


def relations(objects: list[PlacedObject], next_to: float = 0.09) -> list[tuple[str, str, str]]:
    """Every relation ``(target, relation, landmark)`` that holds, from geometry.

    ``on-top-of`` is support. The horizontal relations compare footprint centres of objects that do not stand
    on one another: left/right when the offset is mostly sideways, in-front/behind when mostly in depth (so
    each pair has one direction); ``next-to`` when the footprints are close, in either direction.
    """
    out = []
    for a in objects:
        for b in objects:
            if a is b:
                continue
            if a.support == b.id:
                out.append((a.id, "on-top-of", b.id))
                continue
            if b.support == a.id:
                continue
            dx, dz = float(a.position[0] - b.position[0]), float(a.position[2] - b.position[2])
            if abs(dx) >= abs(dz):
                out.append((a.id, "left-of" if dx < 0 else "right-of", b.id))
            else:
                out.append((a.id, "in-front-of" if dz < 0 else "behind", b.id))
            if a.support is None and b.support is None and _footprint_gap(a, b) < next_to:
                out.append((a.id, "next-to", b.id))
    return out
