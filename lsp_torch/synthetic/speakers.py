"""Simulated speakers: what a person says about the object they point at, with their own habits.

A speaker picks the attributes that tell the target from the other objects (colour, then size, as the
Incremental Algorithm does, in the speaker's preference order), sometimes adds more than needed or less, and
sometimes adds a relation to a landmark: when the noun phrase alone does not single the target out (the
relation is then needed), or as over-specification ("the green book on the table"). Determiners follow use:
"the" for a description that is unique, "a" for one that is not and in "there is a ..."; landmark phrases keep
"the" when only the relation makes them unique (the violations of uniqueness real speakers commit). Speech
recognition errors drop or substitute a word; the ``cleaned`` column keeps what was meant.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lsp_torch.synthetic.scenes import PlacedObject

__all__ = ["SpeakerProfile", "SPEAKERS", "Utterance", "describe", "RELATION_PHRASES", "ASR_CONFUSIONS"]

RELATION_PHRASES: dict[str, tuple[str, ...]] = {
    "on-top-of": ("on", "on top of", "sitting on"),
    "left-of": ("to the left of", "left of"),
    "right-of": ("to the right of", "right of"),
    "in-front-of": ("in front of",),
    "behind": ("behind",),
    "next-to": ("next to", "beside"),
}
#: Words a recogniser confuses with others (the paper's "Green Book we need bread coffee cup").
ASR_CONFUSIONS: dict[str, tuple[str, ...]] = {
    "mug": ("mud", "bug"), "book": ("look", "hook"), "bowl": ("ball", "bold"), "can": ("man", "cat"),
    "box": ("books", "fox"), "bottle": ("model", "bother"), "red": ("bread", "read"), "green": ("grin", "queen"),
    "blue": ("glue",), "yellow": ("hello",), "orange": ("arrange",), "purple": ("people",), "the": ("a", "uh"),
    "on": ("in", "and"), "small": ("smile",), "large": ("charge",), "next": ("text",), "behind": ("find",),
    "ball": ("bowl", "call"), "cube": ("tube",), "cone": ("phone", "cold"),
}  # fmt: skip


@dataclass(frozen=True)
class SpeakerProfile:
    """One simulated person's habits."""

    name: str
    order: tuple[str, ...] = ("color", "size")  # attribute preference after the type
    overspecify: float = 0.2  # chance of each attribute added beyond what is needed
    underspecify: float = 0.02  # chance of leaving out the last needed attribute
    relational: float = 1.0  # propensity for relations, scaled by the corpus' relational share
    frames: dict[str, float] = field(default_factory=lambda: {"{np}": 1.0})
    a_for_unique: float = 0.05  # chance of "a" for a unique description outside "there is"
    synonyms: dict[str, tuple[str, ...]] = field(default_factory=dict)
    synonym_share: float = 0.3


SPEAKERS: dict[str, SpeakerProfile] = {
    "terse": SpeakerProfile(
        "terse", order=("color", "size"), overspecify=0.05, underspecify=0.03, relational=0.6,
        frames={"{np}": 0.8, "{bare}": 0.2}, a_for_unique=0.02,
    ),
    "verbose": SpeakerProfile(
        "verbose", order=("size", "color"), overspecify=0.5, underspecify=0.01, relational=1.2,
        frames={"this is {np}": 0.35, "there is {np_a} on the table": 0.3, "{np}": 0.2, "that is {np}": 0.15},
        a_for_unique=0.1, synonyms={"small": ("little",), "large": ("big",), "mug": ("cup",)}, synonym_share=0.4,
    ),
    "relational": SpeakerProfile(
        "relational", order=("color", "size"), overspecify=0.15, underspecify=0.02, relational=1.8,
        frames={"{np}": 0.6, "pick up {np}": 0.2, "this is {np}": 0.2}, a_for_unique=0.05,
        synonyms={"large": ("big",), "can": ("tin",)}, synonym_share=0.3,
    ),
}  # fmt: skip


@dataclass
class Utterance:
    text: str  # what the recogniser heard
    cleaned: str  # what the speaker said
    pattern: str  # attributes mentioned, GRE3D3 style (tg_col tg_type rel lm_col lm_type)


def _matches(o: PlacedObject, attrs: dict[str, str]) -> bool:
    return all(getattr(o, k if k != "type" else "category") == v for k, v in attrs.items())


def _choose_attributes(rng: np.random.Generator, p: SpeakerProfile, target: PlacedObject,
                       others: list[PlacedObject]) -> dict[str, str]:  # fmt: skip
    """Type plus the attributes (in the speaker's order) that rule out distractors, with over- and
    under-specification."""
    attrs = {"type": target.category}
    distractors = [o for o in others if _matches(o, attrs)]
    needed = []
    for a in p.order:
        value = getattr(target, a)
        if distractors and any(getattr(o, a) != value for o in distractors):
            attrs[a] = value
            needed.append(a)
            distractors = [o for o in distractors if getattr(o, a) == value]
        elif rng.random() < p.overspecify and (a != "size" or any(o.category == target.category for o in others)):
            attrs[a] = value
    if needed and rng.random() < p.underspecify:
        del attrs[needed[-1]]
    return attrs


def _phrase(rng: np.random.Generator, p: SpeakerProfile, attrs: dict[str, str]) -> list[str]:
    words = [attrs[a] for a in ("size", "color") if a in attrs] + [attrs["type"]]
    return [str(rng.choice(p.synonyms[w])) if w in p.synonyms and rng.random() < p.synonym_share else w for w in words]


def _pattern(prefix: str, attrs: dict[str, str]) -> list[str]:
    names = {"size": "size", "color": "col", "type": "type"}
    return [f"{prefix}_{names[a]}" for a in ("size", "color", "type") if a in attrs]


def _pick_frame(rng: np.random.Generator, p: SpeakerProfile) -> str:
    frames = list(p.frames)
    w = np.array([p.frames[f] for f in frames])
    return frames[int(rng.choice(len(frames), p=w / w.sum()))]


def _articles(words: list[str]) -> list[str]:
    """"a" becomes "an" before a vowel."""
    vowel_next = [i + 1 < len(words) and words[i + 1][0] in "aeiou" for i in range(len(words))]
    return ["an" if w == "a" and v else w for w, v in zip(words, vowel_next, strict=True)]


def describe(rng: np.random.Generator, p: SpeakerProfile, target: PlacedObject, objects: list[PlacedObject],
             rels: list[tuple[str, str, str]], relational_share: float, asr_error: float) -> Utterance:  # fmt: skip
    """What speaker ``p`` says about ``target`` in a scene of ``objects`` with relations ``rels``."""
    others = [o for o in objects if o is not target]
    attrs = _choose_attributes(rng, p, target, others)
    matching = [o for o in others if _matches(o, attrs)]
    frame = _pick_frame(rng, p)
    by_id = {o.id: o for o in objects}
    options = [(r, by_id[b]) for a, r, b in rels if a == target.id]
    rel_words: list[str] = []
    pattern = _pattern("tg", attrs)
    if "there is" in frame:
        options = []  # "on the table" is the relation of this frame
    # A needed relation is one that rules out every distractor the noun phrase leaves.
    needed = [(r, b) for r, b in options if matching and not any((m.id, r, b.id) in set(rels) for m in matching)]
    p_rel = min(1.0, relational_share * p.relational)
    chosen = None
    if options and (needed and rng.random() < min(1.0, 2 * p_rel) or rng.random() < p_rel):
        pool = needed or options
        chosen = pool[int(rng.integers(len(pool)))]
    unique = not matching
    if chosen is not None:
        r, landmark = chosen
        unique = unique or (r, landmark) in needed
        l_others = [o for o in objects if o is not landmark]
        l_attrs = _choose_attributes(rng, p, landmark, l_others)
        if rng.random() < 0.5:  # landmarks are often named by type alone, the relation doing the rest
            l_attrs = {"type": landmark.category}
        l_unique = not any(_matches(o, l_attrs) for o in l_others)
        l_det = "the" if l_unique or rng.random() < 0.85 else "a"
        rel_words = [*str(rng.choice(RELATION_PHRASES[r])).split(), l_det, *_phrase(rng, p, l_attrs)]
        pattern += ["rel", *_pattern("lm", l_attrs)]
    det = "the" if unique and rng.random() >= p.a_for_unique else "a"
    np_words = _phrase(rng, p, attrs) + rel_words
    text = frame.format(np=" ".join([det, *np_words]), np_a=" ".join(["a", *np_words]), bare=" ".join(np_words))
    words = _articles(text.split())
    cleaned = " ".join(words)
    if rng.random() < asr_error:
        i = int(rng.integers(len(words)))
        if words[i] in ASR_CONFUSIONS and rng.random() < 0.6:
            words[i] = str(rng.choice(ASR_CONFUSIONS[words[i]]))
        elif len(words) > 2:
            del words[i]
    return Utterance(" ".join(words), cleaned, " ".join(pattern))
