"""Where the interactive system's scenes come from: a corpus in the project layout, a folder of images, or a
folder of RGB-D frames (``color/<name>.png``, ``depth/<name>.png`` in millimetres, ``intrinsics.json`` with
``fx, fy, cx, cy`` and optionally ``user_depth``). Scenes are perceived on first view and cached."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

from lsp_torch.data.corpus import Corpus, CorpusError, Scene, Track
from lsp_torch.perception.scene import PerceivedScene, Perceiver, read_image

__all__ = ["SceneSource", "SourceScene", "corpus_source", "image_folder_source", "rgbd_folder_source"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


@dataclass
class SourceScene:
    index: int
    key: str  # the scene's name in the interaction log: id and a hash of its pixels
    scene: Scene
    perceived: PerceivedScene
    tracks: dict[str, Track] = field(default_factory=dict)


class SceneSource:
    """An ordered list of scenes, perceived lazily."""

    def __init__(self, name: str, scenes: list[Scene], perceiver: Perceiver,
                 tracks: dict[str, dict[str, Track]] | None = None) -> None:  # fmt: skip
        if not scenes:
            raise CorpusError(f"{name}: no scenes")
        self.name = name
        self.scenes = scenes
        self.perceiver = perceiver
        self.tracks = tracks or {}
        self._seen: dict[int, SourceScene] = {}
        self._by_key: dict[str, SourceScene] = {}

    def __len__(self) -> int:
        return len(self.scenes)

    def get(self, index: int) -> SourceScene:
        if index not in self._seen:
            scene = self.scenes[index]
            digest = hashlib.sha1(scene.clean_image.read_bytes()).hexdigest()[:10]
            s = SourceScene(index, f"{scene.id}-{digest}", scene, self.perceiver(scene), self.tracks.get(scene.id, {}))
            self._seen[index] = s
            self._by_key[s.key] = s
        return self._seen[index]

    def by_key(self, key: str) -> SourceScene:
        return self._by_key[key]


def corpus_source(corpus: Corpus, perceiver: Perceiver) -> SceneSource:
    tracks: dict[str, dict[str, Track]] = {}
    for ex in corpus.examples:
        track = corpus.track(ex)
        if track is not None:
            tracks.setdefault(ex.scene_id, {})[ex.track] = track
    return SceneSource(str(corpus.root), list(corpus.scenes.values()), perceiver, tracks)


def _image_scene(path: Path, depth: Path | None = None, extra: dict | None = None) -> Scene:
    h, w = read_image(path).shape[:2]
    return Scene(path.stem, path, path, w, h, None, None, path.stem, (), (), depth, extra or {})


def image_folder_source(root: str | Path, perceiver: Perceiver) -> SceneSource:
    root = Path(root)
    if not root.is_dir():
        raise CorpusError(f"{root}: not a folder of images")
    paths = sorted(p for p in root.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    return SceneSource(str(root), [_image_scene(p) for p in paths], perceiver)


def rgbd_folder_source(root: str | Path, perceiver: Perceiver) -> SceneSource:
    root = Path(root)
    path = root / "intrinsics.json"
    try:
        camera = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as e:
        raise CorpusError(f"{path}: missing (fx, fy, cx, cy of the colour camera)") from e
    except json.JSONDecodeError as e:
        raise CorpusError(f"{path}: not valid JSON ({e})") from e
    if not {"fx", "fy", "cx", "cy"} <= set(camera):
        raise CorpusError(f"{path}: needs fx, fy, cx and cy")
    scenes = []
    for colour in sorted((root / "color").glob("*.png")):
        depth = root / "depth" / colour.name
        if not depth.is_file():
            raise CorpusError(f"{depth}: missing (the depth frame of {colour})")
        extra = {"camera": camera, **({"user_depth": camera["user_depth"]} if "user_depth" in camera else {})}
        scenes.append(_image_scene(colour, depth, extra))
    return SceneSource(str(root), scenes, perceiver)
