"""The one way a config node becomes a settings dataclass: every field from the config, cast to its type, so
that a setting's default lives in ``conf/`` and nowhere else."""

from __future__ import annotations

import dataclasses
import types
import typing
from typing import Any, TypeVar

from omegaconf import DictConfig, ListConfig, OmegaConf

from lsp_torch.errors import ConfigError

__all__ = ["settings_from", "refuse_unknown"]

T = TypeVar("T")


def settings_from(cls: type[T], *nodes: Any, **given: Any) -> T:
    """``cls`` (a settings dataclass) from config: each field from ``given``, else from the first of ``nodes``
    that holds its name. A field that none holds is an error, so a setting's default lives in ``conf/`` and the
    dataclass's own default only serves library use; values are cast to the fields' types (lists to tuples,
    nodes to dicts, nested settings through this function)."""
    hints = typing.get_type_hints(cls)
    values = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if not f.init:
            continue
        if f.name in given:
            value = given[f.name]
        else:
            holder = next((n for n in nodes if n is not None and f.name in n), None)
            if holder is None:
                raise ConfigError(f"{cls.__name__}.{f.name}: not in the config (looked in {_node_names(nodes)})")
            value = holder[f.name]
        values[f.name] = _cast(hints[f.name], value, f"{cls.__name__}.{f.name}")
    return cls(**values)


def _node_names(nodes: tuple[Any, ...]) -> str:
    names = [n._get_full_key(None) or "the root" if isinstance(n, DictConfig) else "a mapping" for n in nodes]
    return ", ".join(names) or "nothing"


def _cast(tp: Any, value: Any, where: str) -> Any:
    if isinstance(value, DictConfig | ListConfig):
        value = OmegaConf.to_container(value, resolve=True)
    if dataclasses.is_dataclass(tp):
        return settings_from(tp, value)  # type: ignore[arg-type]
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None:
            return None
        return _cast(next(a for a in args if a is not type(None)), value, where)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_cast(args[0], v, where) for v in value)
        if len(value) != len(args):
            raise ConfigError(f"{where}={value!r}: must have {len(args)} items")
        return tuple(_cast(a, v, where) for a, v in zip(args, value, strict=True))
    if origin is dict:
        return {str(k): _cast(args[1], v, where) for k, v in value.items()} if args else dict(value)
    if tp is bool and not isinstance(value, bool):
        raise ConfigError(f"{where}={value!r}: must be true or false")
    if tp in (int, float, str, bool):
        try:
            return tp(value)
        except (TypeError, ValueError) as e:
            raise ConfigError(f"{where}={value!r}: must be {tp.__name__}") from e
    return value


def refuse_unknown(cls: type, node: Any, where: str) -> None:
    """A ``ConfigError`` naming the first key of ``node`` (and of its nested settings) that ``cls`` has no field
    for: a typo in a config is refused instead of ignored."""
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(node) - set(names))
    if unknown:
        raise ConfigError(f"{where}: unknown settings {unknown}; known: {sorted(names)}")
    hints = typing.get_type_hints(cls)
    for name, value in node.items():
        if dataclasses.is_dataclass(hints[name]) and hasattr(value, "items"):
            refuse_unknown(hints[name], value, f"{where}.{name}")
