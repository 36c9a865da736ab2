"""Reading a config YAML of the agents side (suites, sweeps): a shipped one by name or a path, a mapping; the
typed schema and its checks are :mod:`vs_gym.schema`'s, the builder the scenario files use too, so every config
kind gives the same errors."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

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
