"""Typed config files: a frozen dataclass is the schema of a YAML mapping (scenarios here, suites and sweeps in
``agents``). One builder, so every config kind refuses the same way: :func:`build` makes the dataclass from a
mapping; each field's check (its metadata, :func:`spec`) converts its value or raises; nested sections
(:func:`section`) and lists (:func:`items`) add their part to the key; an unknown key, a missing field without a
default and a refused value are one error naming the file (``where``) and the full key (``initial.depth``,
``obstacles[0].size``)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import MISSING, field, fields
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")
#: a field's check: the value as the dataclass holds it, or ValueError saying what is wrong with it
Check = Callable[[Any], Any]


class Refusal(ValueError):
    """A value a schema refuses: ``key`` its full key inside the file ("" for the mapping itself), ``what`` what
    is wrong with it; ``unknown`` (the keys not in ``allowed``) and ``missing`` mark the two structural refusals."""

    def __init__(self, key: str, what: str, unknown: Sequence[str] = (), allowed: Sequence[str] = (),
                 missing: bool = False) -> None:
        super().__init__(f"{key} {what}" if key else what)
        self.key, self.what, self.unknown, self.allowed, self.missing = key, what, list(unknown), list(allowed), missing

    def under(self, part: str) -> Refusal:
        """This refusal one level down: ``part`` (a field name or ``[i]``) before its key."""
        key = part + ("" if not self.key else self.key if self.key.startswith("[") else "." + self.key)
        unknown = [part + ("" if u.startswith("[") else ".") + u for u in self.unknown]
        return Refusal(key, self.what, unknown, self.allowed, self.missing)

    def message(self, where: str, quote: bool = False) -> str:
        """``"<where>: <key> <what>"``; ``quote``: ``"<where>: key '<key>': <what>"`` (the scenario files' form)."""
        if self.unknown:
            if quote:
                return f"{where}: key {self.unknown[0]!r}: unknown key (allowed: {sorted(self.allowed)})"
            return f"{where}: unknown key(s) {self.unknown}; allowed: {self.allowed}"
        if self.missing:
            return f"{where}: key {self.key!r}: is missing" if quote else f"{where}: missing key {self.key!r}"
        if not self.key:
            return f"{where}: {self.what}"
        return f"{where}: key {self.key!r}: {self.what}" if quote else f"{where}: {self.key} {self.what}"


def spec(check: Check, **kwargs: Any) -> Any:
    """A dataclass field whose YAML value is checked (and converted) by ``check`` in :func:`build`; ``kwargs``
    those of :func:`dataclasses.field` (``default``, ``default_factory``)."""
    return field(metadata={"check": check}, **kwargs)


def keys_of(schema: type) -> list[str]:
    """The YAML keys of a schema: its fields, in order."""
    return [f.name for f in fields(schema)]


def _refusal(part: str, e: ValueError) -> Refusal:
    """A check's ValueError as a refusal of ``part``: a message starting with ``.`` names a part of the value
    (``.gamma must be ...``)."""
    if isinstance(e, Refusal):
        return e.under(part)
    msg = str(e)
    if msg.startswith("."):
        sub, _, what = msg[1:].partition(" ")
        return Refusal(f"{part}.{sub}", what)
    return Refusal(part, msg)


def fields_from(schema: type[T], data: Any) -> T:
    """The frozen dataclass ``schema`` from the mapping ``data``; a :class:`Refusal` (key relative to ``data``)
    for a non-mapping, an unknown key, a missing field without a default, a value its check refuses, or values
    that the dataclass's own ``__post_init__`` refuses."""
    if not isinstance(data, Mapping):
        raise Refusal("", f"must be a mapping, got {data!r}")
    allowed = keys_of(schema)
    extra = sorted(str(k) for k in set(data) - set(allowed))
    if extra:
        raise Refusal("", "unknown key(s)", unknown=extra, allowed=allowed)
    values = {}
    for f in fields(schema):
        if f.name not in data:
            if f.default is MISSING and f.default_factory is MISSING:
                raise Refusal(f.name, "is missing", missing=True)
            continue
        check = f.metadata.get("check")
        try:
            values[f.name] = data[f.name] if check is None else check(data[f.name])
        except ValueError as e:
            raise _refusal(f.name, e) from None
    try:  # the dataclass's own validation (``__post_init__``) refuses the mapping itself
        return schema(**values)
    except (TypeError, ValueError) as e:
        raise Refusal("", str(e)) from None


@contextmanager
def refused(where: str, error: Callable[[str], Exception] = ValueError, quote: bool = False) -> Iterator[None]:
    """Inside, a :class:`Refusal` becomes ``error(refusal.message(where, quote))``."""
    try:
        yield
    except Refusal as r:
        raise error(r.message(where, quote)) from None


def build(schema: type[T], data: Mapping[str, Any], where: str, error: Callable[[str], Exception] = ValueError,
          quote: bool = False) -> T:
    """The frozen dataclass ``schema`` from the mapping ``data``; a refusal is ``error`` with the message
    ``"<where>: <key> <what is wrong>"`` (unknown keys: ``"<where>: unknown key(s) [...]; allowed: [...]"``;
    a missing one: ``"<where>: missing key 'k'"``; ``quote``: :meth:`Refusal.message`'s quoted form)."""
    with refused(where, error, quote):
        return fields_from(schema, data)


def at(part: str, fn: Callable[..., T], *args: Any) -> T:
    """``fn(*args)`` with its ValueError (or :class:`Refusal`) refusing the key ``part``: for a value checked
    after :func:`build`, against another field (a target against its ``body``)."""
    try:
        return fn(*args)
    except ValueError as e:
        raise _refusal(part, e) from None


# ------------------------------------------------------------------------------------------------ checks
def section(schema: type[T]) -> Callable[[Any], T]:
    """A nested mapping with its own schema (its keys under this field's)."""
    return lambda v: fields_from(schema, v)


def items(check: Check) -> Callable[[Any], tuple[Any, ...]]:
    """A list (empty for a blank value), each item passing ``check`` (its key ``[i]``): a tuple."""
    def check_items(v: Any) -> tuple[Any, ...]:
        if v is None:
            return ()
        if not isinstance(v, list):
            raise ValueError(f"must be a list, got {v!r}")
        return tuple(at(f"[{i}]", check, x) for i, x in enumerate(v))
    return check_items


def values(check: Check) -> Callable[[Any], dict[str, Any]]:
    """A mapping (empty for a blank value), each value passing ``check`` (its key ``<name>.<key>``): a dict."""
    def check_values(v: Any) -> dict[str, Any]:
        return {str(k): at(str(k), check, x) for k, x in mapping(v).items()}
    return check_values


def positive_int(v: Any) -> int:
    """An integer >= 1 (not a bool)."""
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise ValueError(f"must be a positive integer, got {v!r}")
    return v


def non_negative_int(v: Any) -> int:
    """An integer >= 0 (not a bool)."""
    if isinstance(v, bool) or not isinstance(v, int) or v < 0:
        raise ValueError(f"must be a non-negative integer, got {v!r}")
    return v


def number(positive: bool = False, low: float | None = None, high: float | None = None) -> Callable[[Any], float]:
    """A finite real number (not a bool), ``> 0`` if ``positive``, within ``[low, high]`` where given: a float."""
    def check(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise ValueError(f"must be > 0, got {v!r}")
        if low is not None and v < low:
            raise ValueError(f"must be >= {low}, got {v!r}")
        if high is not None and v > high:
            raise ValueError(f"must be <= {high}, got {v!r}")
        return float(v)
    return check


def array(shape: tuple[int, ...] | None = None, positive: bool = False) -> Callable[[Any], np.ndarray]:
    """A finite numeric array of ``shape`` (any shape if None), every entry ``> 0`` if ``positive``."""
    def check(v: Any) -> np.ndarray:
        try:
            a = np.array(v, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"must be numeric, got {v!r}") from None
        if shape is not None and a.shape != shape:
            raise ValueError(f"must have shape {shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"must be finite, got {v!r}")
        if positive and np.any(a <= 0):
            raise ValueError(f"must be > 0, got {v!r}")
        return a
    return check


def boolean(v: Any) -> bool:
    """true or false."""
    if not isinstance(v, bool):
        raise ValueError(f"must be true or false, got {v!r}")
    return v


def text(v: Any) -> str:
    """A string."""
    if not isinstance(v, str):
        raise ValueError(f"must be a string, got {v!r}")
    return v


def mapping(v: Any) -> dict[str, Any]:
    """A mapping (empty for a blank value), copied."""
    if v is None:
        return {}
    if not isinstance(v, dict):
        raise ValueError(f"must be a mapping, got {v!r}")
    return dict(v)


def optional(check: Check) -> Check:
    """``check``, or None for a blank value."""
    return lambda v: None if v is None else check(v)


def one_of(choices: Sequence[Any]) -> Check:
    """One of ``choices``."""
    def check(v: Any) -> Any:
        if v not in choices:
            raise ValueError(f"{v!r} is not one of {list(choices)}")
        return v
    return check


def axis(check: Check) -> Check:
    """A value or a non-empty list of distinct values (a grid axis), each passing ``check``: a tuple."""
    def check_axis(v: Any) -> tuple[Any, ...]:
        vals = list(v) if isinstance(v, list) else [v]
        if not vals:
            raise ValueError("is an empty list")
        if len(set(map(str, vals))) != len(vals):
            raise ValueError(f"lists a value twice: {vals}")
        return tuple(check(x) for x in vals)
    return check_axis
