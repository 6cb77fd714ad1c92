"""Reading a corpus in the layout of GRE3D3 (see ``../shared/data/gre3d3/README.md``).

A corpus is a folder with ``descriptions.csv`` (old Mac ``\\r`` line endings, Latin-1), ``scenes.json``,
``stimuli/`` (what people saw) and ``stimuli_clean/`` (the same images with the pointing arrow painted out,
which is what perception reads). Columns are found by header name, so corpora without ``schema`` or with extra
columns (a per-row ``target``, say) read the same way. Bad rows are skipped, counted and named in a warning;
a scene whose image is missing is an error that names the file.
"""

from __future__ import annotations

import csv
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lsp_torch.errors import InputError

__all__ = ["AnnotatedObject", "Corpus", "CorpusError", "Example", "Scene", "SkippedRow", "Track", "load_corpus"]

log = logging.getLogger(__name__)

#: Header names searched for each field, first match wins.
PARTICIPANT_COLUMNS = ("subjid", "participant", "speaker")
SCENE_COLUMNS = ("sceneid", "scene")
TEXT_COLUMNS = ("desc", "text", "description")
OPTIONAL_COLUMNS = {"cleaned": ("cleaned",), "pattern": ("pattern",), "target": ("target", "targetid"),
                    "track": ("track",), "point_x": ("point_x",), "point_y": ("point_y",)}


class CorpusError(InputError):
    """A corpus file that cannot be read; the message names the file (and row or field)."""


@dataclass(frozen=True)
class AnnotatedObject:
    """One annotated object of a scene: evaluation ground truth, never training input."""

    id: str
    type: str
    color: str
    size: str
    bbox: tuple[int, int, int, int]  # x, y, w, h of the visible pixels
    extra: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)


@dataclass(frozen=True)
class Scene:
    """A scene's annotation (``scenes.json``) and where its images are."""

    id: str
    image: Path
    clean_image: Path
    width: int
    height: int
    arrow_tip: tuple[float, float] | None
    target: str | None
    group: str
    objects: tuple[AnnotatedObject, ...]
    relations: tuple[tuple[str, str, str], ...]
    depth_image: Path | None = None
    extra: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    def object(self, object_id: str) -> AnnotatedObject:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        raise KeyError(f"scene {self.id} has no object {object_id!r}")

    def object_index(self, object_id: str) -> int:
        return [o.id for o in self.objects].index(object_id)


@dataclass(frozen=True)
class Example:
    """One description: (scene, participant, raw text, target object id)."""

    row: int  # line number in descriptions.csv (header is line 1)
    scene_id: str
    participant: str
    text: str
    target: str
    pattern: str = ""
    cleaned: str = ""
    track: str = ""  # id of the pointing gesture's skeleton track (``tracks.json``), when there is one
    point: tuple[float, float] | None = None  # a pixel of the pointed-at segment (a click), when there is one

    @property
    def relational(self) -> bool:
        """Whether the description uses a spatial relation (``rel`` in its attribute pattern)."""
        return "rel" in self.pattern.split()


@dataclass(frozen=True)
class Track:
    """A pointing gesture: right elbow and hand joints per frame, in camera coordinates (metres)."""

    elbow: np.ndarray  # [T, 3]
    hand: np.ndarray  # [T, 3]
    target: str | None = None  # what the person meant to point at (evaluation only)


@dataclass(frozen=True)
class SkippedRow:
    row: int
    reason: str


@dataclass
class Corpus:
    """Scenes and examples of one corpus folder."""

    root: Path
    name: str
    scenes: dict[str, Scene]
    examples: list[Example]
    skipped: list[SkippedRow]
    _tracks: dict[str, Track] | None = field(default=None, repr=False)

    def scene_of(self, example: Example) -> Scene:
        return self.scenes[example.scene_id]

    def track(self, example: Example) -> Track | None:
        """The skeleton track of the example's pointing gesture, if the corpus has one for it."""
        if not example.track:
            return None
        if self._tracks is None:
            self._tracks = _read_tracks(self.root)
        if example.track not in self._tracks:
            raise CorpusError(f"{self.root / 'descriptions.csv'} row {example.row}: track {example.track!r} "
                              f"is not in {self.root / 'tracks.json'}")  # fmt: skip
        return self._tracks[example.track]

    def __len__(self) -> int:
        return len(self.examples)


def _find_column(header: list[str], names: tuple[str, ...], path: Path, required: bool) -> int | None:
    lowered = [h.strip().lower() for h in header]
    for name in names:
        if name in lowered:
            return lowered.index(name)
    if required:
        raise CorpusError(f"{path}: no column named any of {names} in header {header}")
    return None


def _read_json(path: Path, missing: str = "missing") -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as e:
        raise CorpusError(f"{path}: {missing}") from e
    except UnicodeDecodeError as e:
        raise CorpusError(f"{path}: not UTF-8 text (byte {e.start}: {e.object[e.start:e.start + 1]!r})") from e
    except json.JSONDecodeError as e:
        raise CorpusError(f"{path}: not valid JSON ({e})") from e


def _bbox(value: Any, where: str) -> tuple[int, int, int, int]:
    """``[x, y, w, h]`` in pixels (w, h of 0 for an object hidden from view)."""
    if not isinstance(value, (list, tuple)) or len(value) != 4 or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
    ):
        raise CorpusError(f"{where}: bbox must be four numbers [x, y, w, h], got {value!r}")
    x, y, w, h = (int(round(v)) for v in value)
    if w < 0 or h < 0:
        raise CorpusError(f"{where}: bbox {list(value)} has a negative width or height")
    return x, y, w, h


def _read_scenes(root: Path) -> tuple[str, dict[str, Scene]]:
    path = root / "scenes.json"
    data = _read_json(path)
    if not isinstance(data, dict) or not isinstance(data.get("scenes"), dict):
        raise CorpusError(f"{path}: expected a JSON object with a 'scenes' object inside")
    scenes = {}
    for sid, s in data["scenes"].items():
        where = f"{path}: scene {sid!r}"
        if not isinstance(s, dict):
            raise CorpusError(f"{where}: expected an object, found {type(s).__name__}")
        try:
            objects = tuple(
                AnnotatedObject(
                    id=str(o["id"]),
                    type=str(o.get("type", "")),
                    color=str(o.get("color", "")),
                    size=str(o.get("size", "")),
                    bbox=_bbox(o["bbox"], f"{where}: object {o.get('id')!r}"),
                    extra={k: v for k, v in o.items() if k not in {"id", "type", "color", "size", "bbox"}},
                )
                for o in s.get("objects", [])
            )
            image = root / "stimuli" / str(s.get("image", f"{sid}.jpg"))
            clean = root / "stimuli_clean" / f"{Path(str(s.get('image', sid))).stem}.png"
            depth = root / "depth" / f"{Path(str(s.get('image', sid))).stem}.png"
            tip = s.get("arrow_tip")
            known = {"image", "width", "height", "arrow_tip", "target", "group", "objects", "relations"}
            scenes[str(sid)] = Scene(
                id=str(sid),
                image=image,
                clean_image=clean,
                width=int(s["width"]),
                height=int(s["height"]),
                arrow_tip=(float(tip[0]), float(tip[1])) if tip is not None else None,
                target=str(s["target"]) if s.get("target") is not None else None,
                group=str(s.get("group", sid)),
                objects=objects,
                relations=tuple((str(a), str(r), str(b)) for a, r, b in s.get("relations", [])),
                depth_image=depth if depth.exists() else None,
                extra={k: v for k, v in s.items() if k not in known},
            )
        except CorpusError:
            raise
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise CorpusError(f"{where}: bad or missing field ({e!r})") from e
    return str(data.get("corpus", root.name)), scenes


def _read_tracks(root: Path) -> dict[str, Track]:
    path = root / "tracks.json"
    data = _read_json(path, "missing, but descriptions.csv names tracks")
    tracks = {}
    for tid, t in data.items():
        try:
            elbow, hand = np.asarray(t["elbow"], float), np.asarray(t["hand"], float)
        except (KeyError, TypeError, ValueError) as e:
            raise CorpusError(f"{path}: track {tid!r}: bad or missing field ({e!r})") from e
        if elbow.ndim != 2 or elbow.shape[1] != 3 or elbow.shape != hand.shape:
            raise CorpusError(f"{path}: track {tid!r}: elbow and hand must both be [frames, 3]")
        tracks[str(tid)] = Track(elbow, hand, t.get("target"))
    return tracks


def _point(x: str, y: str) -> tuple[float, float] | None:
    try:
        return (float(x), float(y)) if x and y else None
    except ValueError:
        return None


def _check_images(scenes: dict[str, Scene]) -> None:
    for scene in scenes.values():
        if not scene.clean_image.is_file():
            raise CorpusError(f"{scene.clean_image}: image of scene {scene.id} is missing")


def load_corpus(root: str | Path, check_images: bool = True) -> Corpus:
    """Read the corpus at ``root``; bad rows are skipped with a warning naming the row."""
    root = Path(root)
    if not root.is_dir():
        raise CorpusError(f"{root}: corpus folder does not exist")
    name, scenes = _read_scenes(root)
    if check_images:
        _check_images(scenes)
    path = root / "descriptions.csv"
    examples, skipped = _read_descriptions(path, scenes)
    if skipped:
        log.warning("%s: %d row(s) skipped, %d read", path, len(skipped), len(examples))
    return Corpus(root=root, name=name, scenes=scenes, examples=examples, skipped=skipped)


def _read_descriptions(path: Path, scenes: dict[str, Scene]) -> tuple[list[Example], list[SkippedRow]]:
    """The usable rows of ``descriptions.csv`` as examples, and the rows skipped (each with its reason)."""
    try:
        raw = path.read_bytes().decode("latin-1")
    except FileNotFoundError as e:
        raise CorpusError(f"{path}: missing") from e
    rows = list(csv.reader(raw.replace("\r\n", "\n").replace("\r", "\n").split("\n")))
    if not rows or not rows[0]:
        raise CorpusError(f"{path}: empty, expected a header row")
    header = rows[0]
    c_part = _find_column(header, PARTICIPANT_COLUMNS, path, required=True)
    c_scene = _find_column(header, SCENE_COLUMNS, path, required=True)
    c_text = _find_column(header, TEXT_COLUMNS, path, required=True)
    c_opt = {k: _find_column(header, v, path, required=False) for k, v in OPTIONAL_COLUMNS.items()}

    examples: list[Example] = []
    skipped: list[SkippedRow] = []

    def cell(row: list[str], col: int | None) -> str:
        return row[col].strip() if col is not None and col < len(row) else ""

    for line_no, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue  # blank line (the file ends with a line break)
        scene_id = cell(row, c_scene)
        text = cell(row, c_text)
        reason = None
        if scene_id not in scenes:
            reason = f"unknown scene {scene_id!r}"
        elif not text:
            reason = "empty description"
        else:
            target = cell(row, c_opt["target"]) or scenes[scene_id].target
            if target is None:
                reason = "no target (neither a target column nor a scene target)"
            elif target not in {o.id for o in scenes[scene_id].objects}:
                reason = f"target {target!r} is not an object of scene {scene_id}"
        if reason is not None:
            log.warning("%s row %d skipped: %s", path, line_no, reason)
            skipped.append(SkippedRow(line_no, reason))
            continue
        examples.append(
            Example(
                row=line_no,
                scene_id=scene_id,
                participant=cell(row, c_part),
                text=text,
                target=target,  # type: ignore[arg-type]
                pattern=cell(row, c_opt["pattern"]),
                cleaned=cell(row, c_opt["cleaned"]),
                track=cell(row, c_opt["track"]),
                point=_point(cell(row, c_opt["point_x"]), cell(row, c_opt["point_y"])),
            )
        )
    return examples, skipped
