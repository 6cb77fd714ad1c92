"""Learning online from people's examples, in a background worker, with replay and atomic checkpoints.

Each example is one (utterance, scene, pointed-at segment). The worker takes it from a queue, grows the lexicon
and the predicate set when the utterance brings new words (weights of known predicates and parse features are
kept), and takes a few subgradient steps of the max-margin objective on the example together with a replay
sample of earlier ones. After each example the model, the texts and the number of the last example learned
are written atomically, so a restart resumes from there and learns what the log holds beyond it.
"""

from __future__ import annotations

import copy
import logging
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from lsp_torch.generation.search import Description, GenerationSettings, Generator, fit_generator
from lsp_torch.grounding import Grounding, ground
from lsp_torch.io import atomic_torch_save
from lsp_torch.learning.data import Instance
from lsp_torch.learning.exclusivity import ExclusivitySettings
from lsp_torch.learning.model import InferenceStats, LSPModel, ModelSettings
from lsp_torch.learning.normalizer import FeatureNormalizer
from lsp_torch.learning.object_kind import ObjectKindSettings
from lsp_torch.learning.priors import Priors, build_priors
from lsp_torch.learning.shape_bias import ShapeBiasSettings
from lsp_torch.learning.trainer import subgradient_step
from lsp_torch.perception.features import SceneFeatures
from lsp_torch.semantics.lexicon import NOUN_CATEGORIES, induce_lexicon
from lsp_torch.semantics.tokens import tokenize_many

__all__ = ["OnlineSettings", "OnlineLearner", "Taught"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class OnlineSettings:
    """``conf/interact.yaml``, ``online``."""

    steps: int = 3  # subgradient steps per new example
    replay: int = 8  # earlier examples in each step's minibatch
    lr: float = 0.3
    l2: float = 0.3
    min_tag_share: float = 0.2
    noun_categories: tuple[str, ...] = NOUN_CATEGORIES
    locations: bool = False
    seed: int = 0
    # The word-meaning priors, as in training (conf/interact.yaml takes them from ``trainer``; all off by default)
    exclusivity: ExclusivitySettings = ExclusivitySettings()
    shape_bias: ShapeBiasSettings = ShapeBiasSettings()
    object_kind: ObjectKindSettings = ObjectKindSettings()


@dataclass
class Taught:
    """An example for the learner: the log record's sequence number, text, scene and pointed-at segment."""

    seq: int
    text: str
    scene: str
    segment: int
    num_segments: int


def grow(model: LSPModel, texts: list[str], settings: OnlineSettings) -> LSPModel:
    """The model with the lexicon induced from ``texts``; known predicates and parse features keep their weights."""
    lexicon = induce_lexicon(texts, model.settings.determiners, settings.min_tag_share, settings.noun_categories,
                             settings.locations)
    old = model.grounding
    new = LSPModel(lexicon, model.normalizer, int(old.cat_weight.shape[1]), int(old.rel_weight.shape[1]),
                   model.settings, model.solver, seed=settings.seed)  # fmt: skip
    with torch.no_grad():
        g = new.grounding
        for name, i in g.cat_index.items():
            if name in old.cat_index:
                g.cat_weight[i] = old.cat_weight[old.cat_index[name]]
                g.cat_bias[i] = old.cat_bias[old.cat_index[name]]
        for name, i in g.rel_index.items():
            if name in old.rel_index:
                g.rel_weight[i] = old.rel_weight[old.rel_index[name]]
                g.rel_bias[i] = old.rel_bias[old.rel_index[name]]
        for name, i in new.parse_scorer.index.items():
            j = model.parse_scorer.index.get(name)
            if j is not None:
                new.parse_scorer.weight[i] = model.parse_scorer.weight[j]
    return new


def empty_model(settings: ModelSettings, normalizer: FeatureNormalizer, d_cat: int, d_rel: int,
                solver: str = "lp") -> LSPModel:  # fmt: skip
    """A model that knows no words yet (its lexicon grows as people talk)."""
    return LSPModel(induce_lexicon([], settings.determiners), normalizer, d_cat, d_rel, settings, solver)


class OnlineLearner:
    """Owns the live model; ``submit`` queues an example, the worker learns it; reads take the lock."""

    def __init__(self, model: LSPModel, settings: OnlineSettings, generation: GenerationSettings,
                 features: Callable[[str], SceneFeatures], checkpoint: Path, texts: list[str] | None = None,
                 learned: int = 0) -> None:  # fmt: skip
        self.model = model
        self.settings = settings
        self.generation = generation
        self.features = features
        self.checkpoint = Path(checkpoint)
        self.texts: list[str] = list(texts or [])
        self.learned = learned  # sequence number of the last example learned
        self.version = 0
        self.replay: list[Instance] = []
        self.lock = threading.RLock()
        self._queue: queue.Queue[Taught | None] = queue.Queue()
        self._optimizer = torch.optim.Adagrad(model.parameters(), lr=settings.lr)
        self._generator: tuple[int, Generator] | None = None
        self._rng = np.random.default_rng(settings.seed)
        self._thread: threading.Thread | None = None
        self._stopping = threading.Event()
        self.errors: list[str] = []
        self._count_lock = threading.Lock()
        self._outstanding = 0
        self._words = {t.text.lower() for toks in tokenize_many(self.texts) for t in toks} if self.texts else set()

    # ---------------------------------------------------------------- persistence
    @classmethod
    def restore(cls, path: Path, solver: str, settings: OnlineSettings, generation: GenerationSettings,
                features: Callable[[str], SceneFeatures]) -> OnlineLearner:  # fmt: skip
        blob = torch.load(path, weights_only=False)
        model = LSPModel.from_state_dict(blob["model"], solver)
        learner = cls(model, settings, generation, features, path, blob["texts"], int(blob["learned"]))
        learner.version = int(blob.get("version", 0))
        return learner

    def save(self) -> None:
        with self.lock:
            blob = {"model": self.model.state_dict(), "texts": self.texts, "learned": self.learned,
                    "version": self.version}  # fmt: skip
            atomic_torch_save(blob, self.checkpoint)

    # ---------------------------------------------------------------- the worker
    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="online-learner", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop after the example being learned; queued ones stay in the log and are learned after a restart."""
        if self._thread is not None:
            self._stopping.set()
            self._queue.put(None)
            self._thread.join(timeout=120)

    def submit(self, item: Taught) -> None:
        with self._count_lock:
            self._outstanding += 1
        self._queue.put(item)

    def remember(self, item: Taught) -> None:
        """An example learned before a restart: back into the replay buffer without new steps."""
        self.replay.append(self._instance(item))

    @property
    def pending(self) -> int:
        """Examples submitted and not yet learned or skipped (the one being learned included)."""
        with self._count_lock:
            return self._outstanding

    def wait(self, timeout: float = 60.0) -> bool:
        """Block until every submitted example is learned (for tests and benchmarks)."""
        done = threading.Event()
        self._queue.put(_Marker(done))  # type: ignore[arg-type]
        return done.wait(timeout)

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is None or self._stopping.is_set():
                return
            if isinstance(item, _Marker):
                item.event.set()
                continue
            try:
                self.learn(item)
            except Exception as e:  # a bad example must not stop the learner
                log.exception("learning example %d failed", item.seq)
                self.errors.append(f"{item.seq}: {e!r}")
            finally:
                with self._count_lock:
                    self._outstanding -= 1

    def _instance(self, item: Taught) -> Instance:
        tokens = tokenize_many([item.text])[0]
        gold = np.zeros(item.num_segments, dtype=bool)
        gold[item.segment] = True
        return Instance(item.text, tokens, item.scene, gold, item.segment, 1, False, (item.seq,))

    def learn(self, item: Taught) -> None:
        """Learn one example: grow the lexicon if needed, take the steps with replay, checkpoint.

        A failing example is reported (logged, in ``errors``) and skipped: the model, the texts and the optimiser
        stay as they were, and the checkpoint records it as handled so a restart does not retry it."""
        with self.lock:
            texts = [*self.texts, item.text]
            model, optimizer = self.model, self._optimizer
            params = [p.detach().clone() for p in model.parameters()]
            opt_state = copy.deepcopy(optimizer.state_dict())
        try:
            inst = self._instance(item)
            words = {t.text.lower() for t in inst.tokens}
            if not words <= self._words:  # new words: new lexicon entries and predicates
                model = grow(model, texts, self.settings)
                optimizer = torch.optim.Adagrad(model.parameters(), lr=self.settings.lr)
            blocks = self.features(inst.scene_id).cat_blocks
            with self.lock:  # the shape bias projects the (maybe live) model's weights
                priors = build_priors([*self.replay, inst], model, blocks, self.settings)
            self._steps(model, optimizer, inst, priors)
        except Exception as e:
            log.exception("learning example %d (%r) failed; the model is unchanged", item.seq, item.text[:80])
            with self.lock:
                if model is self.model:  # steps on the live model: put its weights back
                    with torch.no_grad():
                        for p, saved in zip(self.model.parameters(), params, strict=True):
                            p.copy_(saved)
                    self._optimizer.load_state_dict(opt_state)
                self.errors.append(f"{item.seq}: {type(e).__name__}: {e}")
                self.learned = item.seq
            self.save()
            return
        with self.lock:
            self.model, self._optimizer, self.texts = model, optimizer, texts
            self._words |= words
            self.replay.append(inst)
            self.learned = item.seq
            self.version += 1
        self.save()

    def _steps(self, model: LSPModel, optimizer: torch.optim.Optimizer, inst: Instance, priors: Priors) -> None:
        """``online.steps`` subgradient steps on the example with a replay sample of earlier ones, under the priors
        of every example so far."""
        stats = InferenceStats()
        for _ in range(self.settings.steps):
            k = min(self.settings.replay, len(self.replay))
            picks = [self.replay[i] for i in self._rng.choice(len(self.replay), size=k, replace=False)] if k else []
            batch = [inst, *picks]
            with self.lock:
                step = subgradient_step(model, optimizer, batch,
                                        lambda b: model.candidates(b.tokens, model.settings.k_train),
                                        self.features, self.settings.l2, stats, prior=priors.on_categories(),
                                        relation_prior=priors.on_relations())  # fmt: skip
                priors.project(model)
            if not step.terms:
                break

    # ---------------------------------------------------------------- reads
    def describe(self, scene: str, segment: int) -> Description | None:
        """A description of the segment with the current model (None when no words resolve to it)."""
        with self.lock:
            if not self.texts:
                return None
            if self._generator is None or self._generator[0] != self.version:
                tokens = tokenize_many(self.texts)
                self._generator = (self.version, fit_generator(self.model, tokens, self.generation))
            return self._generator[1].describe(self.features(scene), segment)

    def ground(self, scene: str, text: str, margin: float, solver: str) -> Grounding:
        """The current model's reading of ``text`` on a scene (``grounding.ground``)."""
        with self.lock:
            return ground(self.model, self.features(scene), text, margin, solver=solver)

    def predict(self, scene: str, text: str) -> list[int]:
        """The segments an utterance refers to under the current model."""
        with self.lock:
            d = self.model.predict(tokenize_many([text])[0], self.features(scene))
            if d is None:
                return []
            return d.referents

    def checksum(self) -> float:
        with self.lock:
            return float(sum(float(p.detach().abs().sum()) for p in self.model.parameters()))


@dataclass
class _Marker:
    event: threading.Event
