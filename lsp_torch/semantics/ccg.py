"""CCG categories and combinators (Steedman), with meanings built alongside categories.

Categories compare by value. A combinator is a direction test plus a semantic operation: forward and backward
application, and forward and backward (harmonic) composition, for the lexicons that need them.
Two atomic categories share the type ``<e,t>``: ``N`` (a noun and its modifiers) and ``NP`` (a noun phrase: a
determiner's result, or a bare noun raised by the unary rule ``N => NP``). Modifiers take ``N`` only, so the
words around a determiner phrase cannot describe its referent; relations take ``NP``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

from lsp_torch.semantics.logic import ET, Fn, Lam, Term, Type, Var, free_vars, fresh_name, simplify

__all__ = ["Category", "Atomic", "Slash", "parse_category", "Rule", "RULES", "N", "NP", "PHRASES", "semantic_type"]


class Category:
    """Base of syntactic categories; equal when they print the same (the printed form is cached)."""

    @cached_property
    def text(self) -> str:
        return str(self)

    @cached_property
    def _hash(self) -> int:
        return hash(self.text)

    def __eq__(self, other: object) -> bool:
        return self is other or (isinstance(other, Category) and self.text == other.text)

    def __hash__(self) -> int:
        return self._hash


@dataclass(frozen=True, eq=False)
class Atomic(Category):
    name: str

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True, eq=False)
class Slash(Category):
    """``res/arg`` (argument to the right, ``forward``) or ``res\\arg`` (to the left)."""

    res: Category
    forward: bool
    arg: Category

    def __str__(self) -> str:
        def wrap(c: Category) -> str:
            return f"({c})" if isinstance(c, Slash) else str(c)

        return f"{wrap(self.res)}{'/' if self.forward else chr(92)}{wrap(self.arg)}"


N = Atomic("N")
NP = Atomic("NP")
PHRASES = (N, NP)  # the categories of a whole description
_ATOMIC_TYPES: dict[str, Type] = {"N": ET, "NP": ET, "S": ET}


def semantic_type(cat: Category) -> Type:
    """The type of the meanings of ``cat`` (``N``: a set of entities, ``<e,t>``)."""
    if isinstance(cat, Atomic):
        if cat.name not in _ATOMIC_TYPES:
            raise ValueError(f"no semantic type for atomic category {cat.name!r}")
        return _ATOMIC_TYPES[cat.name]
    assert isinstance(cat, Slash)
    return Fn(semantic_type(cat.arg), semantic_type(cat.res))


def parse_category(text: str) -> Category:
    """Read ``(N\\N)/N`` and the like; slashes are left-associative."""
    s = text.replace(" ", "")
    pos = 0

    def atom() -> Category:
        nonlocal pos
        if pos < len(s) and s[pos] == "(":
            pos += 1
            c = expr()
            if pos >= len(s) or s[pos] != ")":
                raise ValueError(f"unbalanced parentheses in category {text!r}")
            pos += 1
            return c
        start = pos
        while pos < len(s) and s[pos].isalnum():
            pos += 1
        if start == pos:
            raise ValueError(f"expected a category at {start} in {text!r}")
        return Atomic(s[start:pos])

    def expr() -> Category:
        nonlocal pos
        left = atom()
        while pos < len(s) and s[pos] in "/\\":
            fwd = s[pos] == "/"
            pos += 1
            left = Slash(left, fwd, atom())
        return left

    c = expr()
    if pos != len(s):
        raise ValueError(f"trailing characters in category {text!r}")
    return c


def _compose(f: Term, g: Term, g_arg_type: Type) -> Term:
    name = fresh_name("z", free_vars(f) | free_vars(g))
    z = Var(name, g_arg_type)
    return simplify(Lam(z, f(g(z))))


@dataclass(frozen=True)
class Rule:
    """A binary combinator: ``category(left, right)`` is the result category or None; ``meaning`` builds the
    meaning of a combination the category test allowed (kept apart so a chart can rank before building)."""

    name: str
    category: Callable[[Category, Category], Category | None]
    meaning: Callable[[Category, Term, Category, Term], Term]

    def __call__(self, lc: Category, ls: Term, rc: Category, rs: Term) -> tuple[Category, Term] | None:
        cat = self.category(lc, rc)
        return None if cat is None else (cat, self.meaning(lc, ls, rc, rs))


def _fa_cat(lc: Category, rc: Category) -> Category | None:
    return lc.res if isinstance(lc, Slash) and lc.forward and lc.arg == rc else None


def _ba_cat(lc: Category, rc: Category) -> Category | None:
    return rc.res if isinstance(rc, Slash) and not rc.forward and rc.arg == lc else None


def _fc_cat(lc: Category, rc: Category) -> Category | None:
    # X/Y  Y/Z  =>  X/Z
    if isinstance(lc, Slash) and lc.forward and isinstance(rc, Slash) and rc.forward and lc.arg == rc.res:
        return Slash(lc.res, True, rc.arg)
    return None


def _bc_cat(lc: Category, rc: Category) -> Category | None:
    # Y\Z  X\Y  =>  X\Z
    if isinstance(lc, Slash) and not lc.forward and isinstance(rc, Slash) and not rc.forward and rc.arg == lc.res:
        return Slash(rc.res, False, lc.arg)
    return None


RULES: dict[str, Rule] = {
    "forward_application": Rule("forward_application", _fa_cat, lambda lc, ls, rc, rs: simplify(ls(rs))),
    "backward_application": Rule("backward_application", _ba_cat, lambda lc, ls, rc, rs: simplify(rs(ls))),
    "forward_composition": Rule(
        "forward_composition",
        _fc_cat,
        lambda lc, ls, rc, rs: _compose(ls, rs, semantic_type(rc.arg)),  # type: ignore[attr-defined]
    ),
    "backward_composition": Rule(
        "backward_composition",
        _bc_cat,
        lambda lc, ls, rc, rs: _compose(rs, ls, semantic_type(lc.arg)),  # type: ignore[attr-defined]
    ),
}
