"""Reading a config YAML of the agents side (suites, sweeps): a shipped one by name or a path, a mapping, only
known keys; and :func:`build`, a frozen dataclass from such a mapping, its fields the schema (each field's
``check`` in its metadata, :func:`spec`). One reader, so every config kind gives the same errors."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import MISSING, field, fields
from pathlib import Path
from typing import Any, TypeVar

import yaml


def read_mapping(path: str | Path, shipped_dir: Path, kind: str, label: str, allowed: Iterable[str] | None,
                 shipped: Callable[[], list[str]], expect: str) -> tuple[Path, dict[str, Any]]:
    """``(path, mapping)`` of ``path`` (or of ``shipped_dir/<name>.yaml`` for a bare name). ``FileNotFoundError``
    naming the shipped ones; ``ValueError`` for invalid YAML, a non-mapping (``expect`` says what it should hold) or
    keys not in ``allowed`` (None: the mapping goes to :func:`build`, whose schema checks them). ``kind`` ("suite")
    starts the messages, ``label`` ("suite file") the missing-file one."""
    path = Path(path)
    if not path.is_file() and path.suffix == "" and len(path.parts) == 1 and (shipped_dir / f"{path}.yaml").is_file():
        path = shipped_dir / f"{path}.yaml"
    if not path.is_file():
        raise FileNotFoundError(f"{label} {path} does not exist (shipped {kind}s: {shipped()})")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ValueError(f"{kind} {path}: not valid YAML ({e})") from e
    if not isinstance(data, dict):
        raise ValueError(f"{kind} {path}: expected a mapping with {expect}")
    if allowed is None:
        return path, data
    allowed = list(allowed)
    extra = set(data) - set(allowed)
    if extra:
        raise ValueError(f"{kind} {path}: unknown key(s) {sorted(extra)}; allowed: {allowed}")
    return path, data


T = TypeVar("T")
#: a field's check: the value as the dataclass holds it, or ValueError saying what is wrong with it
Check = Callable[[Any], Any]


def spec(check: Check, **kwargs: Any) -> Any:
    """A dataclass field whose YAML value is checked (and converted) by ``check`` in :func:`build`; ``kwargs``
    those of :func:`dataclasses.field` (``default``, ``default_factory``)."""
    return field(metadata={"check": check}, **kwargs)


def keys_of(schema: type) -> list[str]:
    """The YAML keys of a schema: its fields, in order."""
    return [f.name for f in fields(schema)]


def build(schema: type[T], data: Mapping[str, Any], where: str) -> T:
    """The frozen dataclass ``schema`` from the mapping ``data``: a key that is no field, a missing field without
    a default, or a value its field's check refuses is a ValueError ``"<where>: <key> <what is wrong>"`` (a check's
    message says what is wrong, e.g. ``must be a positive integer, got 0``; one that starts with ``.`` names a part
    of the value, ``.gamma must be ...``)."""
    allowed = keys_of(schema)
    extra = sorted(set(data) - set(allowed))
    if extra:
        raise ValueError(f"{where}: unknown key(s) {extra}; allowed: {allowed}")
    values = {}
    for f in fields(schema):
        if f.name not in data:
            if f.default is MISSING and f.default_factory is MISSING:
                raise ValueError(f"{where}: missing key {f.name!r}")
            continue
        check = f.metadata.get("check")
        try:
            values[f.name] = data[f.name] if check is None else check(data[f.name])
        except ValueError as e:
            msg = str(e)
            raise ValueError(f"{where}: {f.name}{'' if msg.startswith('.') else ' '}{msg}") from None
    return schema(**values)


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


#: modules that moved when agents/ was arranged by job: configs written before still name the old paths
MOVED_MODULES = {f"agents.{m}": f"agents.learn.{m}" for m in ("train", "policies", "wrappers", "vector", "zoo")}


def import_dotted(name: str) -> Any:
    """``package.module.Class`` -> the class (as the Zoo's ``get_class_by_name``); a module of
    :data:`MOVED_MODULES` is read at its new path."""
    module, _, attr = name.rpartition(".")
    module = MOVED_MODULES.get(module, module)
    if not module:
        raise ValueError(f"{name!r} is not a dotted path module.Class")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"cannot import {name!r}: {e}") from e


def env_wrappers(spec: Any) -> list[tuple[Any, dict[str, Any]]]:
    """``env_wrapper`` (dotted name, ``{name: kwargs}`` or a list of those) -> [(class, kwargs)]."""
    if spec is None:
        return []
    out = []
    for item in spec if isinstance(spec, list) else [spec]:
        if isinstance(item, dict):
            if len(item) != 1:
                raise ValueError(f"env_wrapper entry {item!r} must have one key (the class)")
            (name, kw), = item.items()
        else:
            name, kw = item, {}
        out.append((import_dotted(str(name)), dict(kw or {})))
    return out
