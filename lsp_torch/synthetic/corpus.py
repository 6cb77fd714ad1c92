"""Writing a synthetic corpus in the project's corpus layout, and finding or making it in the cache.

``generate_corpus`` writes ``stimuli/`` and ``stimuli_clean/`` (the same rendered colour image: nothing is
drawn on it, the pointing is in the skeleton tracks), ``depth/`` (16-bit PNG, millimetres; not in an RGB-only
corpus, ``render.depth: false``), ``descriptions.csv``
(old Mac line endings and Latin-1, as GRE3D3; one row per utterance with its speaker as participant, its
target and its track), ``scenes.json`` (GRE3D3's keys plus camera, 3D boxes, support and the user's depth),
``tracks.json`` and a ``gold_lexicon.json`` for judging and oracle checks. Each scene is drawn from its own
seed ``(seed, index)``, so files are byte-identical whatever the number of workers, and a run that stops
resumes from the scenes already written.
"""

from __future__ import annotations

import csv
import fcntl
import hashlib
import io
import json
import logging
import os
import shutil
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lsp_torch.errors import ConfigError
from lsp_torch.io import atomic_write_json, atomic_write_text
from lsp_torch.perception.pointing import frame_hits
from lsp_torch.settings import refuse_unknown, settings_from
from lsp_torch.synthetic.render import RenderSettings, render, unoccluded_pixels
from lsp_torch.synthetic.scenes import COLORS, Layout, PlacedObject, SceneSettings, relations, sample_layout
from lsp_torch.synthetic.skeleton import TrackSettings, pointing_track, user_position
from lsp_torch.synthetic.speakers import RELATION_PHRASES, SPEAKERS, describe

__all__ = ["GeneratorSettings", "generate_scene", "generate_corpus", "ensure_corpus", "gold_lexicon"]

log = logging.getLogger(__name__)
GENERATOR_VERSION = 1  # part of the cache key: raise it whenever the same settings would write other files
#: Settings added after corpora were cached, at the value that generates what was generated before them.
NEUTRAL: dict[str, Any] = {"target_categories": (), "render.table_albedo": (0.62, 0.56, 0.47), "render.depth": True}
HEADER = ["subjid", "sceneid", "sceneorder", "desc", "cleaned", "pattern", "target", "track"]
CLICK_COLUMNS = ["point_x", "point_y"]  # an RGB-only corpus's pointing: a click on the object


@dataclass(frozen=True)
class GeneratorSettings:
    """Everything that determines a synthetic corpus (``conf/data/synthetic.yaml``, ``generator``)."""

    scenes: int = 200
    seed: int = 0
    descriptions_per_scene: int = 3
    speakers: dict[str, float] = field(default_factory=lambda: {"terse": 1.0, "verbose": 1.0, "relational": 1.0})
    relational_share: float = 0.35
    asr_error: float = 0.04
    min_visible: int = 250  # pixels; objects hidden more than this are taken off the table
    min_visible_share: float = 0.35
    #: The categories people describe (empty: any object). With some, each scene has at least one object of
    #: them and every description is of one, the bias of real corpora, where people are shown few kinds of target.
    target_categories: tuple[str, ...] = ()
    scene: SceneSettings = field(default_factory=SceneSettings)
    render: RenderSettings = field(default_factory=RenderSettings)
    tracks: TrackSettings = field(default_factory=TrackSettings)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> GeneratorSettings:
        """The settings of a ``generator`` config node (``conf/data/synthetic.yaml``): every key given, none
        unknown (``workers`` says how to generate, not what, and is left out)."""
        d = {k: v for k, v in d.items() if k != "workers"}
        refuse_unknown(cls, d, "synthetic generator settings")
        bad = set(d.get("speakers", {})) - set(SPEAKERS)
        if bad:
            raise ConfigError(f"unknown speakers {sorted(bad)}; known: {sorted(SPEAKERS)}")
        categories = d.get("scene", {}).get("categories", SceneSettings().categories)
        unknown_colours = set(d.get("scene", {}).get("colors", ())) - set(COLORS)
        if unknown_colours:
            raise ConfigError(f"scene.colors: unknown colours {sorted(unknown_colours)}; known: {list(COLORS)}")
        strange = set(d.get("target_categories", ())) - set(categories)
        if strange:
            raise ConfigError(f"target_categories {sorted(strange)} are not among the scene's categories "
                              f"{list(categories)}")
        return settings_from(cls, d)

    def key(self) -> str:
        """The corpus' cache name; a setting added later is left out at its neutral value, so that the corpora
        generated before it keep their folders."""
        d = asdict(self)
        for dotted, neutral in NEUTRAL.items():
            *parents, name = dotted.split(".")
            node = d
            for parent in parents:
                node = node[parent]
            if node[name] == neutral:
                del node[name]
        blob = json.dumps({"v": GENERATOR_VERSION, **d}, sort_keys=True, default=list)
        return hashlib.sha1(blob.encode()).hexdigest()[:12]


def _describable(layout: Layout, g: GeneratorSettings) -> list[PlacedObject]:
    """The objects of a layout people may be asked to describe."""
    return [o for o in layout.objects if not g.target_categories or o.category in g.target_categories]


def _visible_layout(rng: np.random.Generator, g: GeneratorSettings) -> tuple[Layout, Any]:
    """A layout whose objects can all be seen, rendered, with an object people may describe."""
    layout = sample_layout(rng, g.scene)
    while not _describable(layout, g):  # no draw when every object may be described: corpora stay as they were
        layout = sample_layout(rng, g.scene)
    while True:
        shot = render(layout, g.render, rng)
        alone = unoccluded_pixels(layout, g.render)
        hidden = [o for i, o in enumerate(layout.objects)
                  if (shot.instance == i).sum() < max(g.min_visible, g.min_visible_share * alone[i])]  # fmt: skip
        if not hidden or len(layout.objects) <= 2:
            if _describable(layout, g):
                return layout, shot
            return _visible_layout(rng, g)  # every describable object was hidden
        gone = {o.id for o in hidden}
        layout.objects = [o for o in layout.objects if o.id not in gone and o.support not in gone]


def _aim_points(layout: Layout, shoulder: np.ndarray, clearances: tuple[float, ...] = (0.04, 0.025, 0.012, 0.0)
                ) -> tuple[dict[str, np.ndarray], dict[str, bool]]:  # fmt: skip
    """Where the person aims at each object: a point of its box whose ray from the hand meets no other box
    grown by the largest clearance possible before it, so that tracker jitter does not land on a neighbour;
    and whether that clearance is at least the second smallest (the object is in clear view)."""
    lo = np.array([o.box_min for o in layout.objects])
    hi = np.array([o.box_max for o in layout.objects])
    aims, clear_view = {}, {}
    for i, o in enumerate(layout.objects):
        centre = (o.box_min + o.box_max) / 2
        candidates = np.array([centre + np.array([fx * o.half[0], (fy - 0.5) * o.half[1], fz * o.half[2]])
                               for fy in (0.8, 0.5, 0.95, 0.2)
                               for fx, fz in ((0, 0), (-0.4, 0), (0.4, 0), (0, -0.4), (0, 0.4))])  # fmt: skip
        u = (candidates - shoulder) / np.linalg.norm(candidates - shoulder, axis=1, keepdims=True)
        hands = shoulder + 0.57 * u
        aims[o.id], clear_view[o.id] = centre, False
        for n, clearance in enumerate(clearances):
            grown_lo, grown_hi = lo - clearance, hi + clearance
            grown_lo[i], grown_hi[i] = lo[i], hi[i]
            clear = np.nonzero(frame_hits(np.broadcast_to(shoulder, hands.shape), hands, grown_lo, grown_hi) == i)[0]
            if len(clear):
                aims[o.id], clear_view[o.id] = candidates[clear[0]], n < len(clearances) - 2
                break
    return aims, clear_view


def _stand_and_aim(rng: np.random.Generator, g: GeneratorSettings, layout: Layout, base: np.ndarray,
                   target: str | None) -> tuple[np.ndarray, dict[str, np.ndarray]]:  # fmt: skip
    """Where the person stands to point at ``target`` (they step along the table until it is in clear view,
    a few tries at most) and their aim points from there."""
    shoulder = base
    aims, clear = _aim_points(layout, shoulder)
    for _ in range(8):
        if target is None or clear[target]:
            break
        shoulder = np.array([user_position(rng, g.tracks)[0], base[1], base[2]])
        aims, clear = _aim_points(layout, shoulder)
    return shoulder, aims


def generate_scene(g: GeneratorSettings, index: int) -> dict[str, Any]:
    """One scene: image bytes, its ``scenes.json`` entry, its description rows and tracks."""
    rng = np.random.default_rng([g.seed, index])
    sid = str(index + 1)
    layout, shot = _visible_layout(rng, g)
    cam = g.render.camera()
    rels = relations(layout.objects, g.scene.next_to)
    objects = []
    for i, o in enumerate(layout.objects):
        ys, xs = np.nonzero(shot.instance == i)
        bbox = [int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)]
        objects.append({"id": o.id, "type": o.category, "color": o.color, "size": o.size, "bbox": bbox,
                        "box3d": o.box3d, "support": o.support})  # fmt: skip
    base = user_position(rng, g.tracks)
    speakers = list(g.speakers)
    weights = np.array([g.speakers[s] for s in speakers], float)
    rows, tracks = [], {}
    for k in range(g.descriptions_per_scene):
        speaker = speakers[int(rng.choice(len(speakers), p=weights / weights.sum()))]
        pool = _describable(layout, g)
        target = pool[int(rng.integers(len(pool)))]
        utt = describe(rng, SPEAKERS[speaker], target, layout.objects, rels, g.relational_share, g.asr_error)
        row = [speaker, sid, str(k + 1), utt.text, utt.cleaned, utt.pattern, target.id]
        if not g.render.depth:  # no skeleton without depth: the person clicks the object instead
            rows.append([*row, "", *_click(shot.instance, layout.objects.index(target))])
            continue
        dwell = rng.random() >= g.tracks.no_dwell_share
        shoulder, aims = _stand_and_aim(rng, g, layout, base, target.id if dwell else None)
        track = pointing_track(rng, g.tracks, cam, shoulder, aims, target.id if dwell else None)
        tid = f"{sid}-{k}"
        tracks[tid] = {"scene": sid, "target": track.target, "elbow": np.round(track.elbow, 4).tolist(),
                       "hand": np.round(track.hand, 4).tolist()}  # fmt: skip
        rows.append([*row, tid])
    user_depth = float(cam.world_to_camera(base)[2])
    entry = {"image": f"{sid}.png", "width": cam.width, "height": cam.height, "arrow_tip": None, "target": None,
             "group": sid, "objects": objects, "relations": [list(r) for r in rels], "relations_complete": True,
             "camera": cam.as_dict(), "user_depth": round(user_depth, 4),
             "clutter": [{"type": c.category, "box3d": c.box3d} for c in layout.clutter]}  # fmt: skip
    rgb = cv2.imencode(".png", shot.rgb[:, :, ::-1])[1].tobytes()
    depth = cv2.imencode(".png", shot.depth_mm)[1].tobytes() if g.render.depth else None
    return {"id": sid, "entry": entry, "rows": rows, "tracks": tracks, "rgb": rgb, "depth": depth}


def _click(instance: np.ndarray, index: int) -> tuple[str, str]:
    """Where a person clicks an object: its visible pixel farthest from its outline."""
    mask = (instance == index).astype(np.uint8)
    inside = cv2.distanceTransform(np.pad(mask, 1), cv2.DIST_L2, 3)[1:-1, 1:-1]
    y, x = np.unravel_index(int(np.argmax(inside)), inside.shape)
    return str(int(x)), str(int(y))


def gold_lexicon(g: GeneratorSettings) -> dict[str, Any]:
    """Gold meanings of the words the speakers use (for judging and oracle checks, never training)."""
    types: dict[str, list[str]] = {c: [c, c + ("es" if c.endswith("x") else "s")] for c in g.scene.categories}
    colours: dict[str, list[str]] = {c: [c] for c in g.scene.colors}
    sizes: dict[str, list[str]] = {s: [s] for s in g.scene.sizes}
    for p in SPEAKERS.values():
        for word, subs in p.synonyms.items():
            for table in (types, colours, sizes):
                if word in table:
                    table[word] += [s for s in subs if s not in table[word]]
    phrases = {r: list(v) + (["on top of"] if r == "on-top-of" else []) for r, v in RELATION_PHRASES.items()}
    return {"about": "Gold meanings of the synthetic speakers' words, for judging and oracle checks only.",
            "type": types, "color": colours, "size": sizes, "location": {}, "relation": phrases,
            "derived": {"all": "every relation that holds is listed in scenes.json (relations_complete)"}}  # fmt: skip


def _csv_text(rows: list[list[str]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\r")
    w.writerow(HEADER + CLICK_COLUMNS if rows and len(rows[0]) > len(HEADER) else HEADER)
    w.writerows(rows)
    return buf.getvalue()


def _write_scene(part_dir: Path, scene: dict[str, Any]) -> None:
    sid = scene["id"]
    for folder, data in (("stimuli_clean", scene["rgb"]), ("stimuli", scene["rgb"]), ("depth", scene["depth"])):
        if data is None:  # an RGB-only corpus
            continue
        path = part_dir / folder / f"{sid}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    meta = {k: scene[k] for k in ("id", "entry", "rows", "tracks")}
    atomic_write_json(part_dir / "parts" / f"{sid}.json", meta)  # last: marks the scene as written


def _make(args: tuple[GeneratorSettings, int, str]) -> str:
    g, index, part_dir = args
    _write_scene(Path(part_dir), generate_scene(g, index))
    return str(index + 1)


def generate_corpus(g: GeneratorSettings, root: str | Path, workers: int = 2, progress: bool = True) -> Path:
    """Write the corpus of ``g`` to ``root`` (atomically: scenes go to ``root.partial`` first, and a run that
    stops is resumed from the scenes found there)."""
    root = Path(root)
    part_dir = root.with_name(root.name + ".partial")
    (part_dir / "parts").mkdir(parents=True, exist_ok=True)
    todo = [i for i in range(g.scenes) if not (part_dir / "parts" / f"{i + 1}.json").is_file()]
    if len(todo) < g.scenes:
        log.info("resuming synthetic corpus: %d of %d scenes already written", g.scenes - len(todo), g.scenes)
    jobs = [(g, i, str(part_dir)) for i in todo]
    done = g.scenes - len(todo)
    step = max(1, g.scenes // 10)
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(workers) as pool:
            for _ in pool.map(_make, jobs, chunksize=8):
                done += 1
                if progress and done % step == 0:
                    log.info("synthetic corpus: %d/%d scenes", done, g.scenes)
    else:
        for job in jobs:
            _make(job)
            done += 1
            if progress and done % step == 0:
                log.info("synthetic corpus: %d/%d scenes", done, g.scenes)
    scenes, rows, tracks = {}, [], {}
    for i in range(g.scenes):
        meta = json.loads((part_dir / "parts" / f"{i + 1}.json").read_text(encoding="utf-8"))
        scenes[meta["id"]] = meta["entry"]
        rows += meta["rows"]
        tracks.update(meta["tracks"])
    settings = asdict(g)
    atomic_write_json(part_dir / "scenes.json", {"corpus": f"synthetic-{g.key()}", "generator": settings,
                                                 "scenes": scenes})  # fmt: skip
    (part_dir / "descriptions.csv").write_bytes(_csv_text(rows).encode("latin-1"))
    atomic_write_text(part_dir / "tracks.json", json.dumps(tracks, separators=(",", ":")) + "\n")
    atomic_write_json(part_dir / "gold_lexicon.json", gold_lexicon(g))
    shutil.rmtree(part_dir / "parts")
    if root.exists():
        shutil.rmtree(root)
    os.replace(part_dir, root)
    return root


def ensure_corpus(g: GeneratorSettings, cache_dir: str | Path, workers: int = 2) -> Path:
    """The corpus of ``g`` under ``cache_dir/synthetic/<key>``, generated on first use."""
    root = Path(cache_dir) / "synthetic" / g.key()
    if (root / "scenes.json").is_file():
        return root
    root.parent.mkdir(parents=True, exist_ok=True)
    with open(root.parent / f"{root.name}.lock", "w") as lock:  # jobs of a sweep may ask for it at once
        fcntl.flock(lock, fcntl.LOCK_EX)
        if (root / "scenes.json").is_file():
            return root
        log.info("generating synthetic corpus (%d scenes, seed %d) in %s", g.scenes, g.seed, root)
        return generate_corpus(g, root, workers)

