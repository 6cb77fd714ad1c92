"""The web app of ``interact.py``: the page, the JSON API, and the state behind them.

Training: ``POST /api/train`` logs the example durably, queues it for the online learner and replies at once
("Training my model on the text, '...'"); "nothing" is logged as discarded. Generation: ``POST /api/describe``
answers with a description of the segment (and a WAV of it when espeak-ng is installed). ``POST /api/point``
replays a scene's skeleton track: the ray per frame and the frame at which the 15-frame rule fires. Requests
that name an unknown scene, segment or track, or carry an empty or oversized text, get a 4xx with a message
and change nothing; only the page, the scenes' images and generated speech are served.
"""

from __future__ import annotations

import logging
import shutil
import subprocess
import threading
from collections import OrderedDict
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
from fastapi import FastAPI, HTTPException, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response
from omegaconf import DictConfig, OmegaConf
from pydantic import BaseModel, Field

from lsp_torch.config import corpus_from_cfg, folds_from_cfg, perceiver_from_cfg, resolve_path
from lsp_torch.data.corpus import Track
from lsp_torch.data.interactions import InteractionLog, load_interactions
from lsp_torch.evaluation.generation import generation_settings
from lsp_torch.experiment import block_powers, fold_model_path, model_settings
from lsp_torch.grounding import GroundingError
from lsp_torch.interactive.learner import OnlineLearner, OnlineSettings, Taught, empty_model
from lsp_torch.interactive.sources import SceneSource, corpus_source, image_folder_source, rgbd_folder_source
from lsp_torch.learning.model import LSPModel
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.perception.scene import Perceiver, read_image
from lsp_torch.settings import settings_from

__all__ = ["Interaction", "build_interaction", "create_app", "NOTHING"]

log = logging.getLogger(__name__)
NOTHING = "nothing"
CHECKPOINT = "model.pt"


class TrainRequest(BaseModel):
    scene: int
    segment: int
    text: str = Field(max_length=10_000)


class FindRequest(BaseModel):
    scene: int
    text: str = Field(max_length=10_000)


class SegmentRequest(BaseModel):
    scene: int
    segment: int


class PointRequest(BaseModel):
    scene: int
    track: str = Field(max_length=200)


@dataclass
class RequestError(Exception):
    status: int
    message: str


class Interaction:
    """The scene source, the interaction log and the online learner behind the page."""

    def __init__(self, source: SceneSource, log_: InteractionLog, learner: OnlineLearner, max_text: int,
                 speak: bool, max_body: int, find_margin: float, find_solver: str) -> None:  # fmt: skip
        self.source = source
        self.log = log_
        self.learner = learner
        self.max_text = max_text
        self.max_body = max_body
        self.find_margin = find_margin
        self.find_solver = find_solver
        self.espeak = shutil.which("espeak-ng") if speak else None
        self._speech: OrderedDict[str, bytes] = OrderedDict()
        self._speech_lock = threading.Lock()

    # ------------------------------------------------------------ checks
    def _scene(self, index: int):  # type: ignore[no-untyped-def]
        if not 0 <= index < len(self.source):
            raise RequestError(404, f"no scene {index}: the source has scenes 0 to {len(self.source) - 1}")
        return self.source.get(index)

    def _segment(self, s, segment: int) -> None:  # type: ignore[no-untyped-def]
        n = s.perceived.num_segments
        if not 0 <= segment < n:
            raise RequestError(404, f"scene {s.index} has {n} segments (0 to {n - 1}); no segment {segment}")

    # ------------------------------------------------------------ requests
    def scene_info(self, index: int) -> dict[str, Any]:
        s = self._scene(index)
        return {"index": index, "id": s.scene.id, "key": s.key, "width": s.scene.width, "height": s.scene.height,
                "count": len(self.source), "segments": [list(seg.box) for seg in s.perceived.segments],
                "tracks": sorted(s.tracks)}  # fmt: skip

    def image(self, index: int) -> bytes:
        s = self._scene(index)
        path = s.scene.clean_image
        return path.read_bytes() if path.suffix.lower() == ".png" else scene_png(path)

    def train(self, req: TrainRequest) -> dict[str, Any]:
        s = self._scene(req.scene)
        self._segment(s, req.segment)
        text = " ".join(req.text.split())
        if not text:
            raise RequestError(400, "empty description: say what you are pointing at (or 'nothing')")
        if len(text) > self.max_text:
            raise RequestError(413, f"description of {len(text)} characters; at most {self.max_text}")
        box = s.perceived.segments[req.segment].box
        self.log.keep_scene(s.key, s.scene, [seg.box for seg in s.perceived.segments])
        discarded = text.lower().strip(" .!") == NOTHING
        record = self.log.append({"scene": s.key, "segment": req.segment, "box": list(box),
                                  "point": [box[0] + box[2] / 2, box[1] + box[3] / 2], "text": text,
                                  "discarded": discarded, "source_index": req.scene})  # fmt: skip
        if discarded:
            return {"reply": "Discarded: I will not train on this one.", "discarded": True, "seq": record["seq"]}
        self.learner.submit(Taught(record["seq"], text, s.key, req.segment, s.perceived.num_segments))
        return {"reply": f"Training my model on the text, “{text}”", "discarded": False, "seq": record["seq"]}

    def find(self, req: FindRequest) -> dict[str, Any]:
        """The object a description refers to, under the live model; when unsure, the question to ask (the
        person's answer comes back as an ordinary training example)."""
        s = self._scene(req.scene)
        text = " ".join(req.text.split())
        if len(text) > self.max_text:
            raise RequestError(413, f"description of {len(text)} characters; at most {self.max_text}")
        try:
            got = self.learner.ground(s.key, text, self.find_margin, self.find_solver)
        except GroundingError as e:
            raise RequestError(400, str(e)) from None
        out = got.as_dict()
        if got.ambiguous:
            out["reply"] = got.question
        elif got.segment is not None:
            out["reply"] = f"I think you mean this one (segment {got.segment})."
        return out

    def describe(self, req: SegmentRequest) -> dict[str, Any]:
        s = self._scene(req.scene)
        self._segment(s, req.segment)
        d = self.learner.describe(s.key, req.segment)
        text = d.text if d is not None else None
        out: dict[str, Any] = {"text": text, "unique": bool(d.unique) if d is not None else False,
                               "reply": text if text else "I do not know how to describe that yet."}  # fmt: skip
        if text and self.espeak:
            out["audio"] = f"/api/speech/{self._speak(text)}"
        return out

    def point(self, req: PointRequest) -> dict[str, Any]:
        s = self._scene(req.scene)
        if req.track not in s.tracks:
            raise RequestError(404, f"scene {req.scene} has no track {req.track!r}; it has {sorted(s.tracks)}")
        track: Track = s.tracks[req.track]
        trace = s.perceived.trace(track)
        return {"segment": trace.segment, "fired_at": trace.fired_at, "hits": trace.hits.tolist(),
                "rays": self._rays(s, track)}  # fmt: skip

    def status(self) -> dict[str, Any]:
        return {"logged": len(self.log.records()), "learned": self.learner.learned, "version": self.learner.version,
                "pending": self.learner.pending, "predicates": len(self.learner.model.grounding.categories)
                + len(self.learner.model.grounding.relations), "checksum": self.learner.checksum(),
                "errors": self.learner.errors[-5:]}  # fmt: skip

    def speech(self, key: str) -> bytes:
        with self._speech_lock:
            if key not in self._speech:
                raise RequestError(404, f"no speech {key!r}")
            return self._speech[key]

    # ------------------------------------------------------------ helpers
    def _speak(self, text: str) -> str:
        wav = subprocess.run([self.espeak, "--stdout", text], capture_output=True, timeout=10, check=False).stdout  # type: ignore[list-item]
        with self._speech_lock:
            key = f"{len(self._speech)}-{abs(hash(text)) % 10**8}"
            self._speech[key] = wav
            while len(self._speech) > 32:
                self._speech.popitem(last=False)
        return key

    @staticmethod
    def _rays(s, track: Track) -> list[list[float]]:  # type: ignore[no-untyped-def]
        """Per frame, the hand and the point where its ray meets the table, in pixels."""
        cam = s.scene.extra.get("camera", {})
        frame = s.perceived.frame
        out = []
        for elbow, hand in zip(track.elbow, track.hand, strict=True):
            d = hand - elbow
            d = d / max(float(np.linalg.norm(d)), 1e-9)
            end = hand + d * 3.0
            if frame is not None:
                h0, h1 = frame.to_table(hand)[1], frame.to_table(hand + d)[1]
                if h0 > 0 and h1 < h0:
                    end = hand + d * (h0 / (h0 - h1))
            px = [float(cam["fx"] * p[0] / p[2] + cam["cx"]) if p[2] > 0.05 else 0.0 for p in (hand, end)]
            py = [float(cam["fy"] * p[1] / p[2] + cam["cy"]) if p[2] > 0.05 else 0.0 for p in (hand, end)]
            out.append([px[0], py[0], px[1], py[1]])
        return out


def _quote(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} characters)"


def create_app(interaction: Interaction) -> FastAPI:
    """The page and its API over one interaction. Longer than 60 lines on purpose: FastAPI's routes are
    closures declared in one place, each two lines that hand a request to ``Interaction``."""
    app = FastAPI(title="lsp_torch interactive", docs_url=None, redoc_url=None)
    page = resources.files("lsp_torch.interactive").joinpath("static/index.html").read_text(encoding="utf-8")

    @app.middleware("http")
    async def cap_body(request: Request, call_next):  # type: ignore[no-untyped-def]
        size = request.headers.get("content-length")
        if size is not None and size.isdigit() and int(size) > interaction.max_body:
            return JSONResponse({"detail": f"request body of {size} bytes; at most {interaction.max_body}"}, 413)
        return await call_next(request)

    @app.exception_handler(RequestValidationError)
    async def invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        """The validation errors without echoing what was sent beyond a short quote."""
        errors = [{"loc": list(e.get("loc", ())), "msg": e.get("msg", ""), "input": _quote(e.get("input"))}
                  for e in exc.errors()[:5]]  # fmt: skip
        return JSONResponse({"detail": errors}, 422)

    def guard(fn, *args):  # type: ignore[no-untyped-def]
        try:
            return fn(*args)
        except RequestError as e:
            raise HTTPException(status_code=e.status, detail=e.message) from None

    @app.get("/", response_class=HTMLResponse)
    def index() -> str:
        return page

    @app.get("/api/scenes/{index}")
    def scene(index: int) -> dict:
        return guard(interaction.scene_info, index)

    @app.get("/api/scenes/{index}/image")
    def image(index: int) -> Response:
        return Response(guard(interaction.image, index), media_type="image/png")

    @app.post("/api/train")
    def train(req: TrainRequest) -> dict:
        return guard(interaction.train, req)

    @app.post("/api/find")
    def find(req: FindRequest) -> dict:
        return guard(interaction.find, req)

    @app.post("/api/describe")
    def describe(req: SegmentRequest) -> dict:
        return guard(interaction.describe, req)

    @app.post("/api/point")
    def point(req: PointRequest) -> dict:
        return guard(interaction.point, req)

    @app.get("/api/status")
    def status() -> dict:
        return interaction.status()

    @app.get("/api/speech/{key}")
    def speech(key: str) -> Response:
        return Response(guard(interaction.speech, key), media_type="audio/wav")

    return app


def _source(cfg: DictConfig, perceiver: Perceiver) -> SceneSource:
    kind = cfg.source
    if kind == "corpus":
        return corpus_source(corpus_from_cfg(cfg), perceiver)
    if cfg.get("source_root") is None:
        raise ValueError(f"source={kind} needs source_root=DIR")
    if kind == "images":
        return image_folder_source(resolve_path(cfg.source_root), perceiver)
    if kind == "rgbd":
        return rgbd_folder_source(resolve_path(cfg.source_root), perceiver)
    raise ValueError(f"unknown source {kind!r}; known: corpus, images, rgbd")


def _start_model(cfg: DictConfig, source: SceneSource) -> tuple[LSPModel, list[str]]:
    """The trained model of ``run_dir`` (fold ``fold``) with its training texts, or an empty model."""
    if cfg.get("run_dir"):
        path = fold_model_path(resolve_path(cfg.run_dir), int(cfg.fold))
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no trained model (python train.py run_dir={cfg.run_dir})")
        blob = torch.load(path, weights_only=False)
        run_cfg = OmegaConf.create(blob["config"])
        corpus = corpus_from_cfg(run_cfg)
        fold = folds_from_cfg(corpus, run_cfg)[int(cfg.fold)]
        return LSPModel.from_state_dict(blob["model"], cfg.solver.name), [corpus.examples[i].text for i in fold.train]
    feats = [source.get(i).perceived.features for i in range(min(len(source), 50))]
    norm = FeatureNormalizer.fit(feats, block_powers(cfg))
    d_cat, d_rel = int(feats[0].cat.shape[1]), int(feats[0].rel.shape[2])
    return empty_model(model_settings(cfg), norm, d_cat, d_rel, cfg.solver.name), []


def build_interaction(cfg: DictConfig) -> Interaction:
    """Source, log, and learner (resumed from the log folder's checkpoint when there is one)."""
    perceiver = perceiver_from_cfg(cfg)
    source = _source(cfg, perceiver)
    log_dir = resolve_path(cfg.log_dir)
    ilog = InteractionLog(log_dir)
    logged: dict[str, SceneFeatures] = {}

    def features(key: str) -> SceneFeatures:
        try:
            return source.by_key(key).perceived.features
        except KeyError:
            if key not in logged:  # a scene of an earlier session: read back from the log folder
                scene = load_interactions(log_dir).scenes[key]
                logged[key] = perceiver(scene).features
            return logged[key]

    o = cfg.online
    settings = settings_from(OnlineSettings, o, cfg.parser, seed=cfg.seed)
    checkpoint = log_dir / CHECKPOINT
    if checkpoint.is_file():
        learner = OnlineLearner.restore(checkpoint, cfg.solver.name, settings, generation_settings(cfg), features)
        log.info("resumed from %s (learned up to example %d)", checkpoint, learner.learned)
    else:
        model, texts = _start_model(cfg, source)
        learner = OnlineLearner(model, settings, generation_settings(cfg), features, checkpoint, texts)
    sizes: dict[str, int] = {}
    for r in ilog.records():
        if r.get("discarded"):
            continue
        key = str(r["scene"])
        if key not in sizes:
            sizes[key] = len(load_interactions(log_dir).scenes[key].objects)
        item = Taught(int(r["seq"]), str(r["text"]), key, int(r["segment"]), sizes[key])
        (learner.remember if item.seq <= learner.learned else learner.submit)(item)
    learner.start()
    return Interaction(source, ilog, learner, int(cfg.max_text), bool(cfg.speak), int(cfg.max_body),
                       float(cfg.find_margin), str(cfg.find_solver))


def scene_png(path: Path) -> bytes:
    """Any image as PNG bytes (the page shows every scene the same way)."""
    return cv2.imencode(".png", read_image(path))[1].tobytes()
