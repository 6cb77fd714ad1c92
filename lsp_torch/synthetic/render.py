"""Ray-cast rendering of a layout to a shaded RGB image with sensor noise, a depth image in millimetres and
the instance map that gives each object's mask and visible box.

One ray per pixel is intersected with the table, the floor and wall behind it, and every object; the nearest
hit is shaded (Lambert plus ambient, one directional light). Depth noise grows with the square of the distance,
as a structured-light sensor's does; depth is quantised to millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsp_torch.synthetic.camera import Camera
from lsp_torch.synthetic.scenes import COLORS, Layout
from lsp_torch.synthetic.shapes import intersect

__all__ = ["RenderSettings", "Rendered", "render", "unoccluded_pixels", "TABLE", "WALL_Z", "FLOOR_Y"]

TABLE = {"x": (-0.8, 0.8), "z": (-0.4, 1.05)}
WALL_Z = 2.4
FLOOR_Y = -0.74
LIGHT = np.array([-0.35, 0.85, -0.4]) / np.linalg.norm([-0.35, 0.85, -0.4])
PENCIL = (0.95, 0.75, 0.15)


@dataclass(frozen=True)
class RenderSettings:
    """Camera and sensor settings (``generator.render``)."""

    width: int = 320
    height: int = 240
    focal: float = 290.0
    eye: tuple[float, float, float] = (0.0, 0.52, -0.3)
    look_at: tuple[float, float, float] = (0.0, 0.0, 0.36)
    rgb_noise: float = 3.0  # standard deviation, 8-bit levels
    depth_noise: float = 0.0012  # metres at 1 m; grows with distance squared
    ambient: float = 0.38
    table_albedo: tuple[float, float, float] = (0.62, 0.56, 0.47)  # linear RGB; (0.85, 0.85, 0.85) a white table
    depth: bool = True  # write the depth image (false: an RGB-only corpus, segmented from colour alone)

    def camera(self) -> Camera:
        return Camera.looking_at(self.width, self.height, self.focal, self.eye, self.look_at)


@dataclass
class Rendered:
    rgb: np.ndarray  # uint8 [H, W, 3], RGB order
    depth_mm: np.ndarray  # uint16 [H, W]
    instance: np.ndarray  # int16 [H, W]: object index, -1 table or background, -2 clutter


def _planes(o: np.ndarray, d: np.ndarray, table_albedo: tuple[float, float, float]
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Distance, normal and albedo of the table, floor and wall behind it, per ray."""
    n = len(d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_table = -o[1] / d[:, 1]
        p = o + t_table[:, None] * d
        inside_x = (p[:, 0] >= TABLE["x"][0]) & (p[:, 0] <= TABLE["x"][1])
        inside_z = (p[:, 2] >= TABLE["z"][0]) & (p[:, 2] <= TABLE["z"][1])
        on_table = (t_table > 0) & inside_x & inside_z
        t_floor = (FLOOR_Y - o[1]) / d[:, 1]
        t_wall = (WALL_Z - o[2]) / d[:, 2]
    t_floor = np.where(t_floor > 0, t_floor, np.inf)
    t_wall = np.where(t_wall > 0, t_wall, np.inf)
    t = np.where(on_table, t_table, np.minimum(t_floor, t_wall))
    normal = np.zeros((n, 3))
    albedo = np.zeros((n, 3))
    wall = ~on_table & (t_wall <= t_floor)
    floor = ~on_table & ~wall
    normal[on_table | floor] = (0.0, 1.0, 0.0)
    normal[wall] = (0.0, 0.0, -1.0)
    albedo[on_table] = table_albedo
    albedo[floor] = (0.35, 0.33, 0.32)
    albedo[wall] = (0.80, 0.80, 0.76)
    return t, normal, albedo


def _pixel_rect(cam: Camera, lo: np.ndarray, hi: np.ndarray) -> tuple[slice, slice] | None:
    """Rows and columns of the image that the world box ``[lo, hi]`` can cover (its corners' projections)."""
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    pc = cam.world_to_camera(corners)
    if (pc[:, 2] <= 1e-3).any():
        return slice(0, cam.height), slice(0, cam.width)
    uv = cam.project(pc)
    u0, v0 = np.floor(uv.min(0)).astype(int) - 1
    u1, v1 = np.ceil(uv.max(0)).astype(int) + 2
    u0, v0, u1, v1 = max(u0, 0), max(v0, 0), min(u1, cam.width), min(v1, cam.height)
    if u0 >= u1 or v0 >= v1:
        return None
    return slice(v0, v1), slice(u0, u1)


def render(layout: Layout, settings: RenderSettings, rng: np.random.Generator) -> Rendered:
    """Render a layout; ``rng`` draws the sensor noise. Each object is cast only against the rays of the
    pixels its 3D box projects to."""
    cam = settings.camera()
    h, w = cam.height, cam.width
    d = cam.ray_directions()
    o = cam.t
    t, normal, albedo = _planes(o, d, settings.table_albedo)
    t, normal, albedo = t.reshape(h, w), normal.reshape(h, w, 3), albedo.reshape(h, w, 3)
    d2 = d.reshape(h, w, 3)
    instance = np.full((h, w), -1, dtype=np.int16)
    shade = np.ones((h, w))
    things = [(i, ob, COLORS.get(ob.color, PENCIL)) for i, ob in enumerate(layout.objects)]
    things += [(-2, ob, PENCIL) for ob in layout.clutter]
    for idx, ob, colour in things:
        rect = _pixel_rect(cam, ob.box_min, ob.box_max)
        if rect is None:
            continue
        rays = d2[rect].reshape(-1, 3)
        hit = intersect(ob.primitives, o, rays, ob.position, ob.yaw)
        shape = t[rect].shape
        closer = hit.t.reshape(shape) < t[rect]
        t[rect] = np.where(closer, hit.t.reshape(shape), t[rect])
        normal[rect][closer] = hit.normal.reshape(*shape, 3)[closer]
        albedo[rect][closer] = colour
        shade[rect] = np.where(closer, hit.shade.reshape(shape), shade[rect])
        instance[rect][closer] = idx
    lambert = np.clip(normal @ LIGHT, 0.0, None)
    radiance = albedo * (settings.ambient + (1 - settings.ambient) * lambert)[..., None] * shade[..., None]
    srgb = np.clip(radiance, 0, 1) ** (1 / 2.2) * 255.0
    srgb += rng.normal(0.0, settings.rgb_noise, srgb.shape)
    rgb = np.clip(np.rint(srgb), 0, 255).astype(np.uint8)
    z = t * (d2 @ cam.R[2])  # distance along the optical axis
    z = z + rng.normal(0.0, 1.0, z.shape) * settings.depth_noise * z * z
    depth = np.clip(np.rint(z * 1000.0), 0, 65535).astype(np.uint16)
    return Rendered(rgb, depth, instance)


def unoccluded_pixels(layout: Layout, settings: RenderSettings) -> list[int]:
    """How many pixels each object would cover with nothing in front of it (to reject hidden objects)."""
    cam = settings.camera()
    d2 = cam.ray_directions().reshape(cam.height, cam.width, 3)
    out = []
    for ob in layout.objects:
        rect = _pixel_rect(cam, ob.box_min, ob.box_max)
        if rect is None:
            out.append(0)
            continue
        hit = intersect(ob.primitives, cam.t, d2[rect].reshape(-1, 3), ob.position, ob.yaw)
        out.append(int(np.isfinite(hit.t).sum()))
    return out
