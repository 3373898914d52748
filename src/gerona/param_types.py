"""Type checks of parameter values given as plain data (YAML, JSON, keyword dicts) against annotations.

`check_value` accepts a value for an annotation or says what was expected: ``float`` takes numbers and
numeric strings of the float grammar (YAML 1.1 reads ``5e-2`` as a string), never booleans; ``int`` takes
integers (and integral numbers such as ``1e3``); ``bool`` only booleans; ``str`` only strings; a
``Literal`` or an ``Enum`` its values; ``X | None`` also None; ``Any`` anything; a dataclass an instance or a
mapping (a nested section, built and checked by the dataclass that holds it).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from functools import cache
from typing import Any, Literal, Union

from gerona.config_file import parse_float, short_repr
from gerona.errors import ConfigError


class ParamError(ConfigError):
    """A parameter value is refused: ``param`` is its dotted name (relative to the section holding it)."""

    def __init__(self, param: str, detail: str) -> None:
        super().__init__(f"{param}: {detail}")
        self.param = param
        self.detail = detail


class _Refused(Exception):
    """Internal: the value does not fit; ``expected`` says what would."""

    def __init__(self, expected: str) -> None:
        super().__init__(expected)
        self.expected = expected


def _check(tp: Any, value: Any) -> Any:
    if tp is Any or tp is object:
        return value
    origin = typing.get_origin(tp)
    if origin is Union or origin is types.UnionType:
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        wanted = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _check(a, value)
            except _Refused as r:
                wanted.append(r.expected)
        if type(None) in args:
            wanted.append("null (nothing)")
        raise _Refused(" or ".join(wanted))
    if origin is Literal:
        options = typing.get_args(tp)
        if (not isinstance(value, bool) and value in options) or (value is None and None in options):
            return value
        raise _Refused("one of " + ", ".join(repr(o) for o in options))
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise _Refused("true or false")
    if tp is float:
        f = parse_float(value)
        if f is None:
            raise _Refused("a number")
        return f
    if tp is int:
        f = parse_float(value)
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if f is not None and math.isfinite(f) and f == int(f):
            return int(f)
        raise _Refused("an integer")
    if tp is str:
        if isinstance(value, str):
            return value
        raise _Refused("a text (string)")
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        for m in tp:
            if value is m or (not isinstance(value, bool) and value == m.value) or value == m.name:
                return m
        raise _Refused("one of " + ", ".join(repr(m.value) for m in tp))
    if origin in (tuple, list) or tp in (tuple, list):
        if isinstance(value, str | bytes) or not isinstance(value, list | tuple):
            raise _Refused("a list")
        args = typing.get_args(tp)
        if not args or (len(args) == 2 and args[1] is Ellipsis) or origin is list:
            item = args[0] if args else Any
            return (tuple if (origin or tp) is tuple else list)(_check(item, v) for v in value)
        if len(value) != len(args):
            raise _Refused(f"a list of {len(args)} values")
        return tuple(_check(a, v) for a, v in zip(args, value, strict=True))
    if origin is dict or tp is dict:
        if not isinstance(value, dict):
            raise _Refused("a mapping (key: value)")
        return value
    if isinstance(tp, type):
        if isinstance(value, tp):
            return value
        if dataclasses.is_dataclass(tp) and isinstance(value, dict):
            return value  # a nested section: the owning dataclass builds (and checks) it
        raise _Refused(f"a {tp.__name__}")
    return value  # an annotation this module does not know: the constructor decides


def check_value(tp: Any, value: Any, name: str) -> Any:
    """``value`` as the annotation ``tp`` takes it (ints made floats for float fields, numeric strings
    parsed); raises `ParamError` naming ``name`` and the value otherwise."""
    try:
        return _check(tp, value)
    except _Refused as r:
        raise ParamError(name, f"expected {r.expected}, got {short_repr(value)}") from None


@cache
def field_types(params_cls: type) -> dict[str, Any]:
    """The resolved annotations of a dataclass's fields."""
    hints = typing.get_type_hints(params_cls)
    return {f.name: hints.get(f.name, Any) for f in dataclasses.fields(params_cls)}
