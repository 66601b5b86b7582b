"""One typed reader for the tables of the TOML files ubet reads: case files, calibration
configurations and sweep files.

A table is described by a dataclass: its fields are the keys, their annotations the types and
their defaults the defaults (a field without a default is a required key). :func:`parse` checks
a parsed TOML table against it and returns an instance; no key list is kept anywhere else.

Annotations understood: ``bool``, ``int``, ``float``, ``str``, ``Literal[...]``,
``X | None`` (None is "not given": TOML has no null), unions such as ``float | Literal["free"]``,
``tuple[X, ...]`` (a list), ``tuple[X, Y]`` (a list of exactly that length), ``dict[str, X]``
(a table of X), a dataclass (a sub-table) and ``tuple[D, ...]`` of a dataclass D (an array of
tables); a bare ``dict`` is a table whose contents its owner checks. Nothing is converted
silently: an int is accepted where a float is asked for, but a float is not an int
(``draws = 1.5``), a bool is neither (``true`` is not 1) and a string is nothing else
(``draws = "many"``). Floats must be finite.

Field metadata refine a key (use :func:`key`): ``low``/``high`` bound a number (or each number
of a list), ``choices`` restricts a string (or each string of a list) to the given names with a
"did you mean", ``doc`` is added to the error message (units, meaning), ``file=False`` marks a
field that is not a key of the file (its reader fills it), and any other metadata are left to
the reader that owns the dataclass (``run``, ``angle``: groups of keys it treats alike).

Every error is one line: ``[table] key must be <expected>, got <value> (<its type>)``; the file
is named by the reader's caller (``load_case``, ``load_config``, ``load_sweep``).
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import json
import math
import operator
import types
import typing
from typing import Any, Literal, TypeVar, Union

from ..errors import CaseFileError, UBETError, check_keys

__all__ = ["parse", "check", "key", "given", "default_of", "describe"]

T = TypeVar("T")
_MISSING = dataclasses.MISSING


def key(
    default: Any = _MISSING,
    *,
    default_factory: Any = _MISSING,
    low=None,
    high=None,
    choices=None,
    doc: str = "",
    **extra,
) -> Any:
    """A dataclass field for :func:`parse` with bounds, allowed names and a hint; ``extra``
    metadata are kept for the reader that owns the dataclass."""
    meta = {
        k: v
        for k, v in (("low", low), ("high", high), ("choices", choices), ("doc", doc))
        if v not in (None, "")
    }
    meta.update(extra)
    if default_factory is not _MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def default_of(cls, name: str):
    """The default of field ``name`` of dataclass ``cls`` (so that a file's table and the model
    dataclass it fills share one default)."""
    f = cls.__dataclass_fields__[name]
    if f.default is not _MISSING:
        return f.default
    if f.default_factory is not _MISSING:
        return f.default_factory()
    raise TypeError(f"{cls.__name__}.{name} has no default")


def given(obj) -> dict:
    """The fields of a parsed table that are not None (those the file gave, where None is the
    default meaning "not given")."""
    return {
        f.name: getattr(obj, f.name)
        for f in dataclasses.fields(obj)
        if getattr(obj, f.name) is not None
    }


def parse(cls: type[T], table, where: str, error=CaseFileError) -> T:
    """``table`` (a dict from TOML) checked against dataclass ``cls`` (:func:`check`) and made
    an instance of it; an error of the dataclass' own checks becomes ``error`` prefixed with
    ``where`` (an ``error`` passes unchanged)."""
    values = check(cls, table, where, error)
    try:
        return cls(**values)
    except UBETError as err:  # the dataclass' own checks
        if isinstance(err, error) or not where:
            raise
        raise error(f"{where}: {err}") from None


def check(cls, table, where: str, error=CaseFileError) -> dict:
    """The keys ``table`` (a dict from TOML) gives, checked against the fields of dataclass
    ``cls`` and converted (sub-tables to their dataclasses).

    ``where`` names the table in messages (``"[calibration]"``, ``"[[case]] #2"``; ``""`` for
    the top of a file, whose tables are then called sections). Unknown keys name the valid ones
    (with a "did you mean"), a missing required key is named, a value of the wrong type names
    the type expected and the value given. Fields with ``file=False`` metadata are not keys of
    the file (the reader fills them). Every error is one line of ``error``.
    """
    if not isinstance(table, dict):
        raise error(f"{where or 'the file'} must be a table, got {_show(table)}")
    fields, hints = _schema(cls)
    check_keys(table, [f.name for f in fields], where or "the file (sections)", error)
    required = [f.name for f in fields if f.default is _MISSING and f.default_factory is _MISSING]
    missing = [name for name in required if name not in table]
    if missing:
        if where:
            raise error(f"missing key {missing[0]!r} in {where}")
        show = {
            n: f"[[{n}]]" if typing.get_origin(_optional(hints[n])) is tuple else f"[{n}]"
            for n in required
        }
        raise error(
            f"missing section {show[missing[0]]}; the file needs " + ", ".join(show.values())
        )
    return {
        f.name: _value(hints[f.name], table[f.name], (where, f.name), f.metadata, error)
        for f in fields
        if f.name in table
    }


@functools.cache
def _schema(cls) -> tuple[list, dict]:
    """The fields of ``cls`` that are keys of the file, and every field's resolved annotation
    (resolving them is most of the cost of a read: once per class)."""
    fields = [f for f in dataclasses.fields(cls) if f.init and f.metadata.get("file", True)]
    return fields, typing.get_type_hints(cls)


def _label(at: tuple[str, str]) -> str:
    """``[table] key``; a table at the top of a file is ``[key]``."""
    where, name = at
    return f"{where} {name}" if where else f"[{name}]"


def _nested(at: tuple[str, str], index: int | None = None) -> str:
    """The name of a sub-table: ``[a.b]``, ``[a.b #2]``; at the top of a file ``[b]`` and, in an
    array of tables, ``[[b]] #2``."""
    where, name = at
    n = "" if index is None else f" #{index + 1}"
    if not where:
        return f"[{name}]" if index is None else f"[[{name}]]{n}"
    if where.startswith("[") and where.endswith("]") and not where.startswith("[["):
        return f"[{where[1:-1]}.{name}{n}]"
    return f"{where} {name}{n}"


def _show(value) -> str:
    """A value given, as TOML writes it, and its TOML type, for messages."""
    kind = {
        bool: "a boolean",
        int: "an integer",
        float: "a real number",
        str: "a string",
        list: "a list",
        dict: "a table",
    }.get(type(value), type(value).__name__)
    if isinstance(value, float) and not math.isfinite(value):
        kind = "not finite"
    text = _toml(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({kind})"


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if value != value else ("inf" if value > 0 else "-inf")
    if isinstance(value, list):
        return "[" + ", ".join(map(_toml, value)) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    return str(value)


def _optional(tp):
    """``tp`` without its None (TOML has no null: None is only ever the default)."""
    if typing.get_origin(tp) in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) < len(typing.get_args(tp)):
            return args[0] if len(args) == 1 else functools.reduce(operator.or_, args)
    return tp


def describe(tp, meta=None) -> str:
    """The expected value of annotation ``tp`` in words ("a whole number from 1 to 10")."""
    meta = meta or {}
    tp = _optional(tp)
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is bool:
        return "true or false"
    if tp is int or tp is float:
        low, high = meta.get("low"), meta.get("high")
        what = "a whole number" if tp is int else "a real number"
        if low is not None and high is not None:
            return f"{what} from {_num(low)} to {_num(high)}"
        if low is not None:
            return f"{what} >= {_num(low)}"
        if high is not None:
            return f"{what} <= {_num(high)}"
        return what
    if tp is str:
        choices = meta.get("choices")
        return f"one of {', '.join(map(str, choices))}" if choices else "a string"
    if origin is Literal:
        words = [f'"{a}"' if isinstance(a, str) else repr(a) for a in args]
        return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]
    if origin in (Union, types.UnionType):
        return " or ".join(describe(a, meta) for a in args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_plural(describe(args[0], meta))}"
        kinds = {describe(a, meta) for a in args}
        if len(kinds) == 1:
            return f"a list of {len(args)} {_plural(kinds.pop())}"
        return f"a list [{', '.join(describe(a, meta) for a in args)}]"
    if origin is dict:
        return f"a table of {_plural(describe(args[1], meta))}"
    if dataclasses.is_dataclass(tp) or tp is dict:
        return "a table"
    return getattr(tp, "__name__", str(tp))


def _num(x) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def _plural(words: str) -> str:
    for one, many in (
        ("a whole number", "whole numbers"),
        ("a real number", "real numbers"),
        ("a string", "strings"),
        ("a table", "tables"),
        ("true or false", "booleans"),
        ("one of ", "names from "),
        ("a list of", "lists of"),
    ):
        if words.startswith(one):
            return many + words[len(one) :]
    return words


def _fail(at, tp, meta, value, error):
    doc = meta.get("doc")
    return error(
        f"{_label(at)} must be {describe(tp, meta)}{f' ({doc})' if doc else ''}, got {_show(value)}"
    )


def _choose(value: str, choices, at, error) -> None:
    """``error`` unless ``value`` is one of ``choices``, with a "did you mean"."""
    choices = [str(c) for c in choices]
    if value not in choices:
        hint = difflib.get_close_matches(value, choices, n=1)
        did = f"; did you mean {hint[0]!r}?" if hint else ""
        raise error(f"{_label(at)} must be one of {', '.join(choices)}, got {_toml(value)}{did}")


def _number_ok(tp, value, low, high) -> bool:
    """``value`` is a ``tp`` (int, or float: an int or a finite float; never a bool) in
    [low, high]."""
    ok = not isinstance(value, bool) and (
        isinstance(value, int)
        or (tp is float and isinstance(value, float) and math.isfinite(value))
    )
    return ok and (low is None or value >= low) and (high is None or value <= high)


def _value(tp, value, at, meta, error, index=None):
    """``value`` checked against annotation ``tp`` (``at``: the table and key), converted only
    where nothing is lost: int -> float, list -> tuple, table -> dataclass."""
    tp = _optional(tp)
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise _fail(at, tp, meta, value, error)
        return parse(tp, value, _nested(at, index), error)  # type: ignore[arg-type]
    if tp is bool or tp is dict:  # a bare dict: a table its owner reads
        if not isinstance(value, tp):
            raise _fail(at, tp, meta, value, error)
        return value
    if tp is int or tp is float:
        if not _number_ok(tp, value, meta.get("low"), meta.get("high")):
            raise _fail(at, tp, meta, value, error)
        return float(value) if tp is float else value
    if tp is str:
        if not isinstance(value, str):
            raise _fail(at, tp, meta, value, error)
        if meta.get("choices") is not None:
            _choose(value, meta["choices"], at, error)
        return value
    if origin is Literal:
        if not any(type(value) is type(a) and value == a for a in args):
            raise _fail(at, tp, meta, value, error)
        return value
    if origin in (Union, types.UnionType):
        for a in args:
            try:
                return _value(a, value, at, meta, error, index)
            except error:
                continue
        raise _fail(at, tp, meta, value, error)
    if origin is tuple:
        if not isinstance(value, list):
            raise _fail(at, tp, meta, value, error)
        if len(args) == 2 and args[1] is Ellipsis and args[0] in (int, float):  # fast path
            low, high = meta.get("low"), meta.get("high")
            if not all(_number_ok(args[0], v, low, high) for v in value):
                raise _fail(at, tp, meta, value, error)
            return tuple(map(args[0], value))
        if len(args) == 2 and args[1] is Ellipsis:
            items = [args[0]] * len(value)
        elif len(value) == len(args):
            items = list(args)
        else:
            raise _fail(at, tp, meta, value, error)
        if any(dataclasses.is_dataclass(a) for a in items):  # an array of tables
            return tuple(
                _value(a, v, at, meta, error, index=i) for i, (a, v) in enumerate(zip(items, value))
            )
        plain = {k: v for k, v in meta.items() if k != "choices"}
        try:  # the type of every entry first: the message shows the whole list
            out = tuple(_value(a, v, at, plain, error) for a, v in zip(items, value))
        except error:
            raise _fail(at, tp, meta, value, error) from None
        if meta.get("choices") is not None:
            for v in out:
                _choose(v, meta["choices"], at, error)
        return out
    if origin is dict:
        if not isinstance(value, dict):
            raise _fail(at, tp, meta, value, error)
        where, name = at
        return {
            k: _value(args[1], v, (where, f"{name}.{k}"), meta, error) for k, v in value.items()
        }
    raise TypeError(f"ubet.io.tables cannot read the annotation {tp!r}")  # a bug, not input
