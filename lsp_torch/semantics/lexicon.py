"""Lexicon induction (section VII-A of the seed paper, after Krishnamurthy and Kollar 2013).

From POS tags and lemmas alone, with nothing written per corpus:

- a category predicate (named after the lemma) for every noun and adjective, a relation predicate (lemma +
  ``-rel``) for every noun, preposition and verb; adverbs, which the tagger gives to typos such as "infront",
  get both;
- entries whose syntactic types follow the POS tag (below);
- forms of "to be" get identity entries ("there is a mug on the table", "this is X", "the ball is on the cube");
- determiners get ``NP/N : λf.f`` (LSP); for LSP+det, "the" and "a"/"an" get the presupposition entries of
  section V instead, and such determiners cannot be skipped (skipping would throw the presupposition away).

The paper writes determiners as ``N/N``. Here they make an ``NP``, as in standard CCG, and relations take an
``NP``: with ``N/N`` an adjective or noun could modify a determiner phrase, and "ball on top of the cube" had the
reading ``λx.ball(x) ∧ top(x) ∧ the{x|cube(x)}``, which constrains less than the relational one, wins under
learned parse weights and teaches "cube" to fire on balls. The meanings are the paper's.

=========  =====================================================================================
POS        entries
=========  =====================================================================================
NOUN       ``N : λx.w(x)``, ``N/N : λf.λx.w(x) ∧ f(x)``, ``N\\N : λf.λx.f(x) ∧ w(x)``, relation
ADJ        ``N/N : λf.λx.w(x) ∧ f(x)``, ``N : λx.w(x)``, and the relation it names before a relation word,
           ``((N\\N)/NP)/((N\\N)/NP) : λr.λf.λg.λx.∃y.g(x) ∧ w-rel(x,y) ∧ f(y)`` ("on the right side of")
ADV        ``N/N``, ``N\\N`` (as for nouns), relation
ADP, VERB  relation ``(N\\N)/NP : λf.λg.λx.∃y.g(x) ∧ w-rel(x,y) ∧ f(y)``
ADP        also the identities of complex prepositions (below)
VERB       also ``(N\\N)/(N\\N) : λm.m`` ("sitting on the cube", "located in front of")
be         ``N/N : λf.f``, ``NP/NP : λf.f``, ``(N\\N)/(N\\N) : λr.r``
DET        ``NP/N : λf.f``; LSP+det: the ``λf.λx.the{x|f(x)}``, a ``λf.λx.a{x|f(x)}``;
           also the identity that wraps a relation word
locations  (``locations=True``) nouns and adjectives also get the location reading of "on the left":
           ``((N\\N)\\((N\\N)/NP))\\(NP/N) : λd.λr.λg.λx.g(x) ∧ w(x)``
=========  =====================================================================================

Complex prepositions ("in front of", "on top of", "to the right of", "on the left") put a relation noun between
function words. Prepositions and determiners therefore also get identity entries that let them wrap a relation
without adding meaning: ``((N\\N)/NP)/((N\\N)/NP) : λr.r`` ("in" before "front", "the" before "right"); a
preposition also wraps a modifier, ``(N\\N)/(N\\N) : λm.m`` ("on" before "top of the cube") and a noun phrase,
``NP/NP : λf.f`` ("of" before the landmark). A determiner does not wrap a modifier: it would let the landmark's
words describe the referent and drop the presupposition. Which reading is right is the parse model's to learn;
the word-skipping alternative stays.

"The cube on the right" names no landmark: "on the right" says where the cube is. Without a location reading
LSP+det must read it as ``on-rel(x,y) ∧ the{y|right(y)}`` (its "the" can neither be skipped nor wrap a modifier),
which teaches "on" on whatever pair "right" picks. With ``locations`` a noun or adjective takes the determiner
and the preposition before it as arguments and keeps only its own category, ``λg.λx.g(x) ∧ right(x)``; the entry
is the word's own (``lex:right := ...``), so the parse model learns which words are places, and the
determiner's presupposition is absorbed only there.
"""

from __future__ import annotations

import json
import unicodedata
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

from lsp_torch.semantics.ccg import Category, parse_category
from lsp_torch.semantics.logic import And, App, Exists, Lam, Pred, Presup, Term
from lsp_torch.semantics.notation import from_string, predicate_name
from lsp_torch.semantics.tokens import Token, tokenize_many

__all__ = ["LexEntry", "Lexicon", "induce_lexicon", "predicates_of", "DETERMINER_MODES", "RELATION_SUFFIX",
           "relation_name"]

DETERMINER_MODES = ("lsp", "lsp_det")
RELATION_SUFFIX = "-rel"
NOUN_TAGS = ("NOUN", "PROPN")
RELATION_TAGS = ("ADP", "VERB")
PRESUPPOSING = {"the": "the", "a": "a", "an": "a"}
NOUN_CATEGORIES = ("N", "N/N", "N\\N")
_REL = "<e,t>,<<e,t>,<e,t>>"
RELATION_IDENTITY = ("((N\\N)/NP)/((N\\N)/NP)", f"λr:<{_REL}>.r")
MODIFIER_IDENTITY = ("(N\\N)/(N\\N)", "λm:<<e,t>,<e,t>>.m")
#: An adjective before a relation word names the relation ("on the right side of": right-rel, "side" is light)
RELATION_NAMING = "((N\\N)/NP)/((N\\N)/NP)"
PHRASE_IDENTITY = ("NP/NP", "λf.f")
_DET = "<e,t>,<e,t>"
#: "on the left": a place word consumes the determiner, then the preposition, and modifies the noun before them
LOCATION = "((N\\N)\\((N\\N)/NP))\\(NP/N)"


@dataclass(frozen=True)
class LexEntry:
    """``word := category : meaning``."""

    word: str
    category: Category
    term: Term
    source: str  # what made it: a POS tag, "be" or "det"

    @cached_property
    def id(self) -> str:
        return f"{self.word} := {self.category} : {self.term}"

    @cached_property
    def lex_feature(self) -> str:
        """The parse feature of this entry (``lex:<id>``), built once: every parse of every epoch reads it."""
        return f"lex:{self.id}"

    @cached_property
    def type_feature(self) -> str:
        """The feature shared by all entries of one kind (POS source and category), e.g. ``type:NOUN:N/N``."""
        return f"type:{self.source}:{self.category}"


def _cat_entries(w: str, modifiers: Sequence[str]) -> list[tuple[str, str]]:
    templates = {
        "N": f"λx.{w}(x)",
        "N/N": f"λf.λx.{w}(x) ∧ f(x)",
        "N\\N": f"λf.λx.f(x) ∧ {w}(x)",
    }
    return [(c, templates[c]) for c in modifiers]


def relation_name(lemma: str) -> str:
    """The relation predicate a word invokes ("on" -> "on-rel")."""
    return predicate_name(lemma) + RELATION_SUFFIX


def _rel_entry(w: str) -> tuple[str, str]:
    return ("(N\\N)/NP", f"λf.λg.λx.∃y.g(x) ∧ {w}{RELATION_SUFFIX}(x,y) ∧ f(y)")


def _location_entry(w: str) -> tuple[str, str]:
    return (LOCATION, f"λd:<{_DET}>.λr:<{_REL}>.λg.λx.g(x) ∧ {w}(x)")


def _naming_entry(w: str) -> tuple[str, str]:
    return (RELATION_NAMING, f"λr:<{_REL}>.λf.λg.λx.∃y.g(x) ∧ {w}{RELATION_SUFFIX}(x,y) ∧ f(y)")


@dataclass
class Lexicon:
    """Entries by surface word (lemma as fallback) and the predicate vocabulary they use."""

    mode: str = "lsp"
    entries: dict[str, list[LexEntry]] = field(default_factory=dict)
    by_lemma: dict[str, list[LexEntry]] = field(default_factory=dict)
    categories: set[str] = field(default_factory=set)
    relations: set[str] = field(default_factory=set)
    unskippable: set[str] = field(default_factory=set)
    noun_categories: tuple[str, ...] = NOUN_CATEGORIES
    locations: bool = False

    def __len__(self) -> int:
        return sum(len(v) for v in self.entries.values())

    def lookup(self, token: Token) -> list[LexEntry]:
        got = self.entries.get(token.text.lower())
        if got:
            return got
        return self.by_lemma.get(token.lemma, [])

    def skippable(self, token: Token) -> bool:
        return token.text.lower() not in self.unskippable

    def add(self, word: str, lemma: str, category: str, term: str, source: str) -> None:
        entry = LexEntry(word, parse_category(category), from_string(term), source)
        for table, key in ((self.entries, word), (self.by_lemma, lemma)):
            bucket = table.setdefault(key, [])
            if all(e.id != entry.id for e in bucket):
                bucket.append(entry)

    def add_token(self, tok: Token) -> None:
        """Entries for one tagged token, growing the predicate set as needed."""
        word, lemma, pos = tok.text.lower(), tok.lemma, tok.pos
        if lemma == "be":
            self.add(word, lemma, "N/N", "λf.f", "be")
            self.add(word, lemma, *PHRASE_IDENTITY, "be")
            self.add(word, lemma, *MODIFIER_IDENTITY, "be")
            return
        if pos == "DET":
            kind = PRESUPPOSING.get(word)
            if self.mode == "lsp_det" and kind is not None:
                self.add(word, lemma, "NP/N", f"λf.λx.{kind}{{x|f(x)}}", "det")
                self.unskippable.add(word)
            else:
                self.add(word, lemma, "NP/N", "λf.f", "det")
            self.add(word, lemma, *RELATION_IDENTITY, "det")
            return
        if pos == "VERB":  # "sitting on", "located in front of": a copula-like verb before a modifier
            self.add(word, lemma, *MODIFIER_IDENTITY, pos)
        if pos == "ADP":
            for cat, term in (PHRASE_IDENTITY, RELATION_IDENTITY, MODIFIER_IDENTITY):
                self.add(word, lemma, cat, term, pos)
        if not _is_predicate_name(lemma):
            return
        name = predicate_name(lemma)
        cat_modes: list[str] = []
        relation = False
        if pos in NOUN_TAGS:
            cat_modes, relation = list(self.noun_categories), True
        elif pos == "ADJ":
            cat_modes = ["N/N", "N"]
            self.add(word, lemma, *_naming_entry(name), pos)
            self.relations.add(relation_name(lemma))
        elif pos == "ADV":
            cat_modes, relation = ["N/N", "N\\N"], True
        elif pos in RELATION_TAGS:
            relation = True
        for cat, term in _cat_entries(name, cat_modes):
            self.add(word, lemma, cat, term, pos)
        if self.locations and pos in (*NOUN_TAGS, "ADJ"):
            self.add(word, lemma, *_location_entry(name), pos)
        if cat_modes:
            self.categories.add(name)
        if relation:
            cat, term = _rel_entry(name)
            self.add(word, lemma, cat, term, pos)
            self.relations.add(relation_name(lemma))

    def predicate_words(self) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
        """For each category and relation predicate, the words (surface forms and lemmas) that invoke it."""
        cats: dict[str, set[str]] = {}
        rels: dict[str, set[str]] = {}
        for table in (self.entries, self.by_lemma):
            for key, es in table.items():
                for e in es:
                    for pred in predicates_of(e.term):
                        target = rels if pred.arity == 2 else cats
                        target.setdefault(pred.name, set()).update({key, e.word})
        return cats, rels

    def stats(self) -> dict[str, int]:
        return {"entries": len(self), "categories": len(self.categories), "relations": len(self.relations)}

    def to_json(self) -> str:
        """The lexicon as JSON (entries in the paper's notation), for checkpoints."""
        rows = [
            {"word": w, "category": str(e.category), "term": str(e.term), "source": e.source}
            for w, es in sorted(self.entries.items())
            for e in es
        ]
        lemmas = {w: sorted({str(e.term) for e in es}) for w, es in sorted(self.by_lemma.items())}
        return json.dumps(
            {"mode": self.mode, "noun_categories": list(self.noun_categories), "locations": self.locations,
             "entries": rows, "lemmas": list(lemmas), "unskippable": sorted(self.unskippable),
             "categories": sorted(self.categories), "relations": sorted(self.relations),
             "by_lemma": [{"lemma": lem, "word": e.word, "category": str(e.category), "term": str(e.term),
                           "source": e.source} for lem, es in sorted(self.by_lemma.items()) for e in es]},
            ensure_ascii=False, indent=1,
        )  # fmt: skip

    @classmethod
    def from_json(cls, text: str) -> Lexicon:
        data = json.loads(text)
        lex = cls(mode=data["mode"], noun_categories=tuple(data.get("noun_categories", NOUN_CATEGORIES)),
                  locations=data.get("locations", False))
        for row in data["entries"]:
            entry = LexEntry(row["word"], parse_category(row["category"]), from_string(row["term"]), row["source"])
            lex.entries.setdefault(row["word"], []).append(entry)
        for row in data["by_lemma"]:
            entry = LexEntry(row["word"], parse_category(row["category"]), from_string(row["term"]), row["source"])
            lex.by_lemma.setdefault(row["lemma"], []).append(entry)
        lex.categories = set(data["categories"])
        lex.relations = set(data["relations"])
        lex.unskippable = set(data["unskippable"])
        return lex


def predicates_of(term: Term) -> set[Pred]:
    """The predicate constants a term uses."""
    if isinstance(term, Pred):
        return {term}
    if isinstance(term, App):
        return predicates_of(term.fn) | predicates_of(term.arg)
    if isinstance(term, (Lam, Exists, Presup)):
        return predicates_of(term.body)
    if isinstance(term, And):
        return set().union(*(predicates_of(p) for p in term.parts))
    return set()


def _is_predicate_name(lemma: str) -> bool:
    """Whether a lemma is a word (letters of any script, digits, marks, "-", "_"), not a number or a symbol."""
    return bool(lemma) and lemma[0].isalpha() and all(
        c.isalnum() or c in "-_" or unicodedata.category(c).startswith("M") for c in lemma
    )


def induce_lexicon(
    texts: Iterable[str],
    mode: str = "lsp",
    min_tag_share: float = 0.2,
    noun_categories: Sequence[str] = NOUN_CATEGORIES,
    locations: bool = False,
) -> Lexicon:
    """Induce a lexicon from training utterances.

    A word gets entries for each POS tag it carries in at least ``min_tag_share`` of its occurrences, so that
    occasional tagger slips ("green" as a proper noun) do not add readings the word never has.
    ``noun_categories`` are the syntactic types of nouns' category entries (a subset of N, N/N, N\\N);
    ``locations`` adds the location reading of "on the left" to nouns and adjectives.
    """
    bad = set(noun_categories) - set(NOUN_CATEGORIES)
    if bad or "N" not in noun_categories:
        raise ValueError(f"noun_categories must include N and be among {NOUN_CATEGORIES}, got {list(noun_categories)}")
    if mode not in DETERMINER_MODES:
        raise ValueError(f"determiner mode must be one of {DETERMINER_MODES}, got {mode!r}")
    if not 0.0 <= min_tag_share <= 1.0:
        raise ValueError(f"min_tag_share must be in [0, 1], got {min_tag_share}")
    seen: dict[str, Counter[Token]] = {}
    for toks in tokenize_many(texts):
        for tok in toks:
            seen.setdefault(tok.text.lower(), Counter())[tok] += 1
    lex = Lexicon(mode=mode, noun_categories=tuple(noun_categories), locations=locations)
    for word in sorted(seen):
        counts = seen[word]
        total = sum(counts.values())
        tags: Counter[str] = Counter()
        for tok, c in counts.items():
            tags[tok.pos] += c
        for tok in sorted(counts, key=lambda t: (-counts[t], t.pos, t.lemma)):
            if tags[tok.pos] / total >= min_tag_share or tags[tok.pos] == max(tags.values()):
                lex.add_token(tok)
    return lex
