"""The seed paper's notation for logical forms: reading it (the printer, ``to_string``, lives with the terms).

``λx.∃y.orange(x) ∧ mug(x) ∧ on-rel(x,y) ∧ the{y|table(y)}`` — a binder's scope runs to the end of its term,
``∧`` binds tighter than binders, ``the{y|φ}`` / ``a{y|φ}`` mark a presupposition on ``{y | φ}``. ASCII works too:
``\\x.``, ``exists y.``, ``&``. Variable types follow the name (``f``, ``g``, ``h``: ``<e,t>``; others: ``e``)
unless annotated (``λr:<<e,t>,<e,t>>.r``); the printer annotates exactly where the name does not tell.
"""

from __future__ import annotations

import re
import unicodedata

from lsp_torch.semantics.logic import (
    PRESUPPOSITION_KINDS,
    And,
    E,
    Exists,
    Fn,
    Lam,
    Pred,
    Presup,
    Term,
    Type,
    Var,
    default_type,
    to_string,
)  # fmt: skip

__all__ = ["to_string", "from_string", "NotationError", "default_type", "predicate_name"]


class NotationError(ValueError):
    """A logical form that cannot be read; the message gives the position."""


#: Words the reader takes for notation when they stand where a name is read.
_RESERVED = ("exists",)


def predicate_name(word: str) -> str:
    """The predicate name of a word of any script, in one normal form (NFC), that ``from_string`` reads back.

    Only names the reader would take for notation (a leading "λ", as in Greek words, or "exists") or that start
    with "_" get a "_" in front, so distinct words keep distinct names and ASCII words keep their own.
    """
    name = unicodedata.normalize("NFC", word)
    if name.startswith(("_", "λ")) or name in _RESERVED:
        return "_" + name
    return name


# A name starts with a letter of any script or "_" and runs on over ASCII word characters and "-" and over any
# other non-ASCII character but the notation's own (so combining marks, as in Devanagari, stay in the name).
_TOKEN = re.compile(
    r"\s*(?:(?P<lam>λ|\\)|(?P<ex>∃|exists\b)|(?P<and>∧|&)"
    r"|(?P<ident>[^\W\d](?:[\w\-]|[^\x00-\x7f\s∧∃])*)|(?P<sym><|>|[().,:{}|]))"
)


class _Reader:
    def __init__(self, text: str) -> None:
        self.text = text
        self.tokens: list[tuple[str, str, int]] = []
        pos = 0
        while pos < len(text):
            if text[pos:].strip() == "":
                break
            m = _TOKEN.match(text, pos)
            if m is None or m.end() == pos:
                raise NotationError(f"unexpected character {text[pos]!r} at {pos} in {text!r}")
            kind = m.lastgroup or ""
            self.tokens.append((kind, m.group(kind), m.start(kind)))
            pos = m.end()
        self.i = 0

    def peek(self) -> tuple[str, str, int] | None:
        return self.tokens[self.i] if self.i < len(self.tokens) else None

    def take(self, value: str | None = None, kind: str | None = None) -> tuple[str, str, int]:
        tok = self.peek()
        if tok is None:
            raise NotationError(f"unexpected end of {self.text!r}, expected {value or kind}")
        if (value is not None and tok[1] != value) or (kind is not None and tok[0] != kind):
            raise NotationError(f"expected {value or kind} at {tok[2]} in {self.text!r}, found {tok[1]!r}")
        self.i += 1
        return tok

    def type_(self) -> Type:
        tok = self.take()
        if tok[1] == "e":
            return E
        if tok[1] == "t":
            return Type("t")
        if tok[1] != "<":
            raise NotationError(f"expected a type at {tok[2]} in {self.text!r}")
        a = self.type_()
        self.take(",")
        r = self.type_()
        self.take(">")
        return Fn(a, r)

    def binder_var(self) -> Var:
        name = self.take(kind="ident")[1]
        ty = default_type(name)
        if self.peek() is not None and self.peek()[1] == ":":  # type: ignore[index]
            self.take(":")
            ty = self.type_()
        self.take(".")
        return Var(name, ty)

    def term(self, scope: dict[str, Var]) -> Term:
        tok = self.peek()
        if tok is not None and tok[0] in ("lam", "ex"):
            self.take()
            v = self.binder_var()
            body = self.term({**scope, v.name: v})
            return Lam(v, body) if tok[0] == "lam" else Exists(v, body)
        parts = [self.application(scope)]
        while self.peek() is not None and self.peek()[0] == "and":  # type: ignore[index]
            self.take()
            nxt = self.peek()
            if nxt is not None and nxt[0] in ("lam", "ex"):
                parts.append(self.term(scope))  # a binder in last position scopes to the end
                break
            parts.append(self.application(scope))
        return parts[0] if len(parts) == 1 else And(tuple(parts))

    def application(self, scope: dict[str, Var]) -> Term:
        tok = self.peek()
        if tok is None:
            raise NotationError(f"unexpected end of {self.text!r}")
        head: Term
        if tok[1] == "(":
            self.take("(")
            head = self.term(scope)
            self.take(")")
        elif tok[0] == "ident":
            self.take()
            name = tok[1]
            nxt = self.peek()
            if name in PRESUPPOSITION_KINDS and nxt is not None and nxt[1] == "{":
                self.take("{")
                vname = self.take(kind="ident")[1]
                if vname not in scope:
                    raise NotationError(f"presupposition on unbound variable {vname!r} in {self.text!r}")
                self.take("|")
                body = self.term(scope)
                self.take("}")
                return Presup(name, scope[vname], body)
            if name in scope:
                head = scope[name]
            elif nxt is not None and nxt[1] == "(":
                args = self.arguments(scope)
                return Pred(name, len(args))(*args)
            else:
                head = Var(name, default_type(name))
        else:
            raise NotationError(f"unexpected {tok[1]!r} at {tok[2]} in {self.text!r}")
        while self.peek() is not None and self.peek()[1] == "(":  # type: ignore[index]
            head = head(*self.arguments(scope))
        return head

    def arguments(self, scope: dict[str, Var]) -> list[Term]:
        self.take("(")
        args = [self.term(scope)]
        while self.peek() is not None and self.peek()[1] == ",":  # type: ignore[index]
            self.take(",")
            args.append(self.term(scope))
        self.take(")")
        return args


def from_string(text: str) -> Term:
    """Read a logical form written in the paper's notation."""
    r = _Reader(text)
    t = r.term({})
    if r.peek() is not None:
        tok = r.peek()
        raise NotationError(f"unexpected {tok[1]!r} at {tok[2]} in {text!r}")  # type: ignore[index]
    return t
