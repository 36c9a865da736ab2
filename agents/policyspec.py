"""Policy specs: the one parser of the strings that name a policy on every command line.

A spec is one of

* ``NAME``: an analytic policy of :data:`baselines.POLICIES` (``ibvs``, ``nf``, ...);
* ``zoo:NAME``: a shipped agent (:data:`ZOO_NAMES`), resolved by env id and robot in :mod:`agents.learn.zoo`;
* ``PATH.zip``: an SB3 model (unpickled on load: trusted files only);
* ``PATH.json``: an agent description (:mod:`agents.learn.safemodel`, loaded without unpickling).

``PolicySpec.parse(text)`` checks the syntax, the baseline and zoo names and that a path names an existing file;
anything else is a one-line :class:`PolicySpecError` (a ValueError) naming the spec. Whether a shipped agent exists
for a given env and robot is :func:`agents.learn.zoo.resolve_model_path`'s question, not the parser's.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import baselines
from agents import ALGOS

Kind = Literal["baseline", "zoo", "zip", "json"]
KINDS: tuple[Kind, ...] = ("baseline", "zoo", "zip", "json")
ZOO_PREFIX = "zoo:"
#: file suffix -> kind of a path spec
SUFFIXES: dict[str, Kind] = {".zip": "zip", ".json": "json"}
#: what ``zoo:NAME`` may name: the agent of an SB3 algorithm, or the pixel agent distilled by
#: :mod:`agents.learn.distill`
ZOO_NAMES = (*ALGOS, "pixels")
#: the accepted forms, for messages
FORMS = "zoo:ALGO, PATH.zip or PATH.json"


class PolicySpecError(ValueError):
    """A policy spec that names no policy (one line, naming the spec)."""


class PolicyFileNotFoundError(PolicySpecError, FileNotFoundError):
    """A ``PATH.zip`` / ``PATH.json`` spec whose file does not exist (both a ValueError and a FileNotFoundError)."""


def label_of(text: str) -> str:
    """A file-name-safe label (``runs/x/model.zip`` -> ``runs_x_model``; ``.json`` alike): never a path, never
    hidden, never empty."""
    s = re.sub(r"\.(zip|json)$", "", text)
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", s)
    return re.sub(r"\.{2,}", "_", s).strip("._") or "policy"


@dataclass(frozen=True)
class PolicySpec:
    """A parsed policy spec. ``text``: as given (results record it as their ``policy``); ``kind``: one of
    :data:`KINDS`; ``name``: the baseline name, the zoo name (``sac`` of ``zoo:sac``) or the path as given."""

    text: str
    kind: Kind
    name: str

    def __str__(self) -> str:
        return self.text

    @property
    def path(self) -> Path | None:
        """The file of a ``zip`` or ``json`` spec (relative to the working directory), else None."""
        return Path(self.name) if self.kind in ("zip", "json") else None

    @property
    def label(self) -> str:
        """The label of its output files (``<label>.json`` / ``.csv``), see :func:`label_of`."""
        return label_of(self.text)

    @property
    def is_agent(self) -> bool:
        """A learned agent (``zoo``, ``zip`` or ``json``), loaded by :func:`agents.learn.zoo.load_agent`."""
        return self.kind != "baseline"

    @property
    def unpickles(self) -> bool:
        """Loading it unpickles a file (a ``PATH.zip``), which can run code in it."""
        return self.kind == "zip"

    @property
    def has_description(self) -> bool:
        """It loads from an agent description (``zoo:`` or ``PATH.json``), which may set ``observation_kwargs``."""
        return self.kind in ("zoo", "json")

    @staticmethod
    def classify(text: str) -> Kind | None:
        """The kind ``text`` has by its form alone (no name or file checked), or None for one that is no spec."""
        if not isinstance(text, str) or not text:
            return None
        if text.startswith(ZOO_PREFIX):
            return "zoo"
        for suffix, kind in SUFFIXES.items():
            if text.endswith(suffix) and len(text) > len(suffix):
                return kind
        if text in baselines.POLICIES:
            return "baseline"
        return None

    @classmethod
    def parse(cls, text: str | PolicySpec, check_file: bool = True) -> PolicySpec:
        """``text`` -> a PolicySpec (a PolicySpec is returned as is). PolicySpecError for an unknown baseline
        name (listing the known ones), an unknown zoo name, a path without ``.zip``/``.json`` and, with
        ``check_file``, a path that is no existing file (:class:`PolicyFileNotFoundError`)."""
        if isinstance(text, PolicySpec):
            return text
        if not isinstance(text, str):
            raise PolicySpecError(f"a policy spec is a string (NAME, {FORMS}), got {type(text).__name__} {text!r}")
        if not text.strip():
            raise PolicySpecError(f"empty policy spec: use a baseline name ({', '.join(sorted(baselines.POLICIES))}), "
                                  f"{FORMS}")
        kind = cls.classify(text)
        if kind == "zoo":
            name = text[len(ZOO_PREFIX):]
            if name not in ZOO_NAMES:
                raise PolicySpecError(f"unknown algorithm {name!r} in {text}; choose one of {list(ZOO_NAMES)}")
            return cls(text, "zoo", name)
        if kind in ("zip", "json"):
            if check_file:
                path = Path(text)
                if not path.exists():
                    raise PolicyFileNotFoundError(f"model file {text!r} does not exist")
                if not path.is_file():
                    raise PolicySpecError(f"model file {text!r} is not a file")
            return cls(text, kind, text)
        if kind == "baseline":
            return cls(text, "baseline", text)
        if "/" in text or "\\" in text or Path(text).suffix:
            raise PolicySpecError(f"unknown policy {text!r}: a model file must end in .zip (SB3, unpickled) or "
                                  ".json (agent description)")
        raise PolicySpecError(f"unknown policy {text!r}; use one of {sorted(baselines.POLICIES)}, {FORMS}")


__all__ = ["FORMS", "KINDS", "SUFFIXES", "ZOO_NAMES", "ZOO_PREFIX", "Kind", "PolicyFileNotFoundError", "PolicySpec",
           "PolicySpecError", "label_of"]
