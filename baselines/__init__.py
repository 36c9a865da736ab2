"""Reference policies: classical IBVS/PBVS and the controllers of the two seed papers.

``policy = baselines.make(name, env, **kwargs)``; ``action, state = policy.predict(obs)``.
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym

from baselines.base import BasePolicy

#: name -> "module:Class"
POLICIES: dict[str, str] = {
    "ibvs": "baselines.ibvs:IBVSPolicy",
    "pbvs": "baselines.pbvs:PBVSPolicy",
    "nf": "baselines.nf:NavigationFunctionPolicy",
    "image-potential": "baselines.potentials:ImagePotentialPolicy",
    "barrier-potential": "baselines.potentials:BarrierPotentialPolicy",
    "planned-ibvs": "baselines.planned:PlannedIBVSPolicy",
}


def policy_class(name: str) -> type[BasePolicy]:
    """The class registered as ``name`` (ValueError naming the known ones for an unknown name)."""
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; known policies: {sorted(POLICIES)}")
    module, cls = POLICIES[name].split(":")
    return getattr(importlib.import_module(module), cls)


def make(name: str, env: gym.Env, **kwargs: Any) -> BasePolicy:
    """Build the reference policy ``name`` for ``env``."""
    return policy_class(name)(env, **kwargs)


__all__ = ["BasePolicy", "POLICIES", "make", "policy_class"]
