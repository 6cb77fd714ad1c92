"""A typed lambda calculus for LSP's logical forms, with capture-avoiding beta-reduction.

Terms are frozen, hashable values; two terms are equal when they are alpha-equivalent (equality and hash both
use a de Bruijn key). Fresh variable names are chosen against the terms involved, never from a global counter.

``Presup(kind, var, body)`` is a formula that asserts ``body`` and marks the set ``{var | body}`` with a
determiner presupposition (section V of the seed paper): ``the`` (exactly one element) or ``a`` (a singleton
subset that replaces the set upward). ``var`` is a reference to a variable bound outside, not a binder.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

__all__ = [
    "Type", "E", "T", "Fn", "ET", "Term", "Var", "Pred", "App", "Lam", "And", "Exists", "Presup",
    "TypeError_", "simplify", "type_of", "free_vars", "conjuncts", "atom_parts", "normalize",
    "PRESUPPOSITION_KINDS", "to_string", "default_type",
]  # fmt: skip

PRESUPPOSITION_KINDS = ("the", "a")


# ---------------------------------------------------------------- types
@dataclass(frozen=True)
class Type:
    """A simple type: ``e`` (entities), ``t`` (truth values) or a function type ``<a,r>``."""

    name: str = ""
    arg: Type | None = None
    res: Type | None = None

    def __str__(self) -> str:
        return self.name if self.arg is None else f"<{self.arg},{self.res}>"


E = Type("e")
T = Type("t")


def Fn(arg: Type, res: Type) -> Type:  # noqa: N802  (a type constructor)
    return Type(arg=arg, res=res)


ET = Fn(E, T)


class TypeError_(TypeError):  # noqa: N801
    """A term that is not well typed."""


# ---------------------------------------------------------------- terms
class Term:
    """Base of all terms; equality is alpha-equivalence."""

    @cached_property
    def key(self) -> tuple:
        return _key(self, ())

    @cached_property
    def _hash(self) -> int:
        return hash(self.key)

    def __eq__(self, other: object) -> bool:
        return self is other or (isinstance(other, Term) and self._hash == other._hash and self.key == other.key)

    def __hash__(self) -> int:
        return self._hash

    def __call__(self, *args: Term) -> Term:
        out: Term = self
        for a in args:
            out = App(out, a)
        return out

    def __str__(self) -> str:
        return to_string(self)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self}>"


@dataclass(frozen=True, eq=False, repr=False)
class Var(Term):
    name: str
    type: Type = E


@dataclass(frozen=True, eq=False, repr=False)
class Pred(Term):
    """A predicate constant: a category (arity 1) or a relation (arity 2)."""

    name: str
    arity: int = 1


@dataclass(frozen=True, eq=False, repr=False)
class App(Term):
    fn: Term
    arg: Term


@dataclass(frozen=True, eq=False, repr=False)
class Lam(Term):
    var: Var
    body: Term


@dataclass(frozen=True, eq=False, repr=False)
class And(Term):
    parts: tuple[Term, ...]


@dataclass(frozen=True, eq=False, repr=False)
class Exists(Term):
    var: Var
    body: Term


@dataclass(frozen=True, eq=False, repr=False)
class Presup(Term):
    kind: str
    var: Var
    body: Term

    def __post_init__(self) -> None:
        if self.kind not in PRESUPPOSITION_KINDS:
            raise ValueError(f"presupposition kind must be one of {PRESUPPOSITION_KINDS}, got {self.kind!r}")


def _key(t: Term, env: tuple[str, ...]) -> tuple:
    if isinstance(t, Var):
        for depth, name in enumerate(reversed(env)):
            if name == t.name:
                return ("b", depth)
        return ("f", t.name, str(t.type))
    if isinstance(t, Pred):
        return ("p", t.name, t.arity)
    if isinstance(t, App):
        return ("@", _key(t.fn, env), _key(t.arg, env))
    if isinstance(t, Lam):
        return ("λ", str(t.var.type), _key(t.body, env + (t.var.name,)))
    if isinstance(t, Exists):
        return ("∃", str(t.var.type), _key(t.body, env + (t.var.name,)))
    if isinstance(t, And):
        return ("∧",) + tuple(_key(p, env) for p in t.parts)
    if isinstance(t, Presup):
        return ("P", t.kind, _key(t.var, env), _key(t.body, env))
    raise TypeError(f"not a term: {t!r}")


# ---------------------------------------------------------------- structure
def free_vars(t: Term) -> frozenset[str]:
    """Names of the free variables of ``t`` (cached on the term: terms are immutable)."""
    got = t.__dict__.get("_fv")
    if got is None:
        got = _free_vars(t)
        object.__setattr__(t, "_fv", got)
    return got


def _free_vars(t: Term) -> frozenset[str]:
    if isinstance(t, Var):
        return frozenset({t.name})
    if isinstance(t, Pred):
        return frozenset()
    if isinstance(t, App):
        return free_vars(t.fn) | free_vars(t.arg)
    if isinstance(t, (Lam, Exists)):
        return free_vars(t.body) - {t.var.name}
    if isinstance(t, And):
        return frozenset().union(*(free_vars(p) for p in t.parts))
    if isinstance(t, Presup):
        return free_vars(t.body) | {t.var.name}
    raise TypeError(f"not a term: {t!r}")


def _all_names(t: Term) -> set[str]:
    if isinstance(t, Var):
        return {t.name}
    if isinstance(t, Pred):
        return set()
    if isinstance(t, App):
        return _all_names(t.fn) | _all_names(t.arg)
    if isinstance(t, (Lam, Exists)):
        return _all_names(t.body) | {t.var.name}
    if isinstance(t, And):
        return set().union(*(_all_names(p) for p in t.parts))
    if isinstance(t, Presup):
        return _all_names(t.body) | {t.var.name}
    raise TypeError(f"not a term: {t!r}")


def fresh_name(base: str, avoid: set[str] | frozenset[str]) -> str:
    """``base`` or ``base`` with the smallest numeric suffix not in ``avoid``."""
    stem = base.rstrip("0123456789") or base
    if base not in avoid:
        return base
    i = 1
    while f"{stem}{i}" in avoid:
        i += 1
    return f"{stem}{i}"


def substitute(t: Term, name: str, value: Term) -> Term:
    """``t[name := value]``, renaming binders that would capture free variables of ``value``."""
    if isinstance(t, Var):
        return value if t.name == name else t
    if isinstance(t, Pred):
        return t
    if isinstance(t, App):
        return App(substitute(t.fn, name, value), substitute(t.arg, name, value))
    if isinstance(t, And):
        return And(tuple(substitute(p, name, value) for p in t.parts))
    if isinstance(t, Presup):
        var = t.var
        if var.name == name:
            if not isinstance(value, Var):
                raise TypeError_(f"a presupposition mark refers to {name}, which cannot become {value}")
            var = value
        return Presup(t.kind, var, substitute(t.body, name, value))
    if isinstance(t, (Lam, Exists)):
        if t.var.name == name or name not in free_vars(t.body):
            return t
        var, body = t.var, t.body
        value_free = free_vars(value)
        if var.name in value_free:
            new = fresh_name(var.name, value_free | _all_names(body) | {name})
            body = substitute(body, var.name, Var(new, var.type))
            var = Var(new, var.type)
        return type(t)(var, substitute(body, name, value))
    raise TypeError(f"not a term: {t!r}")


def simplify(t: Term) -> Term:
    """Beta-normal form, with nested conjunctions flattened and existentials pulled out of conjunctions.

    The normal form is cached on the term, so re-simplifying shared subterms costs nothing.
    """
    got = t.__dict__.get("_nf")
    if got is None:
        got = _simplify(t)
        object.__setattr__(t, "_nf", got)
        if got is not t:
            object.__setattr__(got, "_nf", got)
    return got


def _simplify(t: Term) -> Term:
    if isinstance(t, (Var, Pred)):
        return t
    if isinstance(t, App):
        fn, arg = simplify(t.fn), simplify(t.arg)
        if isinstance(fn, Lam):
            return simplify(substitute(fn.body, fn.var.name, arg))
        return App(fn, arg)
    if isinstance(t, Lam):
        return Lam(t.var, simplify(t.body))
    if isinstance(t, Exists):
        return Exists(t.var, simplify(t.body))
    if isinstance(t, Presup):
        return Presup(t.kind, t.var, simplify(t.body))
    if isinstance(t, And):
        return _prenex_and([simplify(p) for p in t.parts])
    raise TypeError(f"not a term: {t!r}")


def _prenex_and(parts: list[Term]) -> Term:
    """``(∃y.φ) ∧ ψ`` as ``∃y.φ ∧ ψ`` (renaming y if ψ uses it), with conjunctions flattened."""
    binders: list[Var] = []
    flat: list[Term] = []
    names = [_all_names(p) for p in parts]
    for i, p in enumerate(parts):
        others: set[str] = set().union(*(n for j, n in enumerate(names) if j != i))
        while isinstance(p, Exists):
            var, body = p.var, p.body
            if var.name in others or any(b.name == var.name for b in binders):
                new = fresh_name(var.name, others | _all_names(body) | {b.name for b in binders})
                body = substitute(body, var.name, Var(new, var.type))
                var = Var(new, var.type)
            binders.append(var)
            p = body
        flat.extend(p.parts if isinstance(p, And) else (p,))
    out: Term = flat[0] if len(flat) == 1 else And(tuple(flat))
    for var in reversed(binders):
        out = Exists(var, out)
    return out


def type_of(t: Term, env: dict[str, Type] | None = None) -> Type:
    """The type of ``t``; raises ``TypeError_`` naming the offending subterm."""
    env = env or {}
    if isinstance(t, Var):
        return env.get(t.name, t.type)
    if isinstance(t, Pred):
        ty = T
        for _ in range(t.arity):
            ty = Fn(E, ty)
        return ty
    if isinstance(t, App):
        f, a = type_of(t.fn, env), type_of(t.arg, env)
        if f.arg is None or f.arg != a:
            raise TypeError_(f"cannot apply {t.fn} : {f} to {t.arg} : {a}")
        assert f.res is not None
        return f.res
    if isinstance(t, Lam):
        return Fn(t.var.type, type_of(t.body, {**env, t.var.name: t.var.type}))
    if isinstance(t, Exists):
        body = type_of(t.body, {**env, t.var.name: t.var.type})
        if body != T:
            raise TypeError_(f"body of {t} has type {body}, expected t")
        return T
    if isinstance(t, And):
        for p in t.parts:
            if type_of(p, env) != T:
                raise TypeError_(f"conjunct {p} of {t} is not of type t")
        return T
    if isinstance(t, Presup):
        if type_of(t.var, env) != E or type_of(t.body, env) != T:
            raise TypeError_(f"presupposition {t} must mark an entity variable in a formula")
        return T
    raise TypeError(f"not a term: {t!r}")


def conjuncts(t: Term) -> tuple[Term, ...]:
    """The conjuncts of a formula (itself if it is not a conjunction)."""
    return t.parts if isinstance(t, And) else (t,)


def atom_parts(t: Term) -> tuple[Pred, tuple[Term, ...]] | None:
    """``(predicate, arguments)`` when ``t`` is a predicate applied to all its arguments, else None."""
    args: list[Term] = []
    while isinstance(t, App):
        args.append(t.arg)
        t = t.fn
    if isinstance(t, Pred) and len(args) == t.arity:
        return t, tuple(reversed(args))
    return None


def normalize(t: Term) -> Term:
    """Beta-normal form with conjuncts sorted: a canonical form for comparing meanings (cached on the term, as
    ``simplify``'s normal form is: a chart's root meanings recur in every re-parse)."""
    got = t.__dict__.get("_canon")
    if got is None:
        got = _sort(simplify(t), ())
        object.__setattr__(t, "_canon", got)
    return got


def _sort(t: Term, env: tuple[str, ...]) -> Term:
    if isinstance(t, And):
        parts = [_sort(p, env) for p in t.parts]
        return And(tuple(sorted(parts, key=lambda p: repr(_key(p, env)))))
    if isinstance(t, (Lam, Exists)):
        return type(t)(t.var, _sort(t.body, env + (t.var.name,)))
    if isinstance(t, Presup):
        return Presup(t.kind, t.var, _sort(t.body, env))
    if isinstance(t, App):
        return App(_sort(t.fn, env), _sort(t.arg, env))
    return t


# ---------------------------------------------------------------- the paper's notation, printed
def default_type(name: str) -> Type:
    """The type a variable name implies when it carries no annotation."""
    return ET if name[:1] in ("f", "g", "h") else E


def _binder(sym: str, v: Var) -> str:
    ann = "" if v.type == default_type(v.name) else f":{v.type}"
    return f"{sym}{v.name}{ann}."


def to_string(t: Term) -> str:
    """The paper's notation for ``t``."""
    if isinstance(t, Var):
        return t.name
    if isinstance(t, Pred):
        return t.name
    if isinstance(t, Lam):
        return _binder("λ", t.var) + to_string(t.body)
    if isinstance(t, Exists):
        return _binder("∃", t.var) + to_string(t.body)
    if isinstance(t, Presup):
        return f"{t.kind}{{{t.var.name}|{to_string(t.body)}}}"
    if isinstance(t, And):
        return " ∧ ".join(f"({to_string(p)})" if isinstance(p, (Lam, Exists, And)) else to_string(p) for p in t.parts)
    if isinstance(t, App):
        atom = atom_parts(t)
        if atom is not None:
            pred, args = atom
            return f"{pred.name}({','.join(to_string(a) for a in args)})"
        args: list[Term] = []
        fn: Term = t
        while isinstance(fn, App):
            args.append(fn.arg)
            fn = fn.fn
        head = fn.name if isinstance(fn, (Var, Pred)) else f"({to_string(fn)})"
        return head + "".join(f"({to_string(a)})" for a in reversed(args))
    raise TypeError(f"not a term: {t!r}")
