"""Reference policies: classical IBVS/PBVS and the controllers of the two seed papers.

``policy = baselines.make(name, env, **kwargs)``; ``action, state = policy.predict(obs)``.

Default gains: ``baselines/configs/<name>.yaml`` (written by ``vs-gym tune``; shipped as ``baselines/configs``)
maps env id -> robot -> ``{kwargs: {...}, tuned: {...}, tiers: {<tier>: {kwargs: {...}, tuned: {...}}}}``;
:func:`make` passes that ``kwargs`` for the env's id and robot (updated by the tier's, for a suite of that tier:
``vs-gym tune --tier robust``), under any explicit keyword arguments.
"""

from __future__ import annotations

import importlib
from pathlib import Path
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
    "visibility-planner": "baselines.visibility_planner:VisibilityPlannerPolicy",
}


def policy_class(name: str) -> type[BasePolicy]:
    """The class registered as ``name`` (ValueError naming the known ones for an unknown name)."""
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; known policies: {sorted(POLICIES)}")
    module, cls = POLICIES[name].split(":")
    return getattr(importlib.import_module(module), cls)


#: tuned gains, ``<name>.yaml`` (a link to baselines/configs in a checkout)
CONFIG_DIR = Path(__file__).resolve().parent / "configs"


def gains_path(name: str) -> Path:
    """The gains file of policy ``name`` (it may not exist)."""
    policy_class(name)
    return CONFIG_DIR / f"{name}.yaml"


def tuned_gains(name: str, env_id: str | None, robot: str | None, tier: str | None = None) -> dict[str, Any]:
    """The tuned keyword arguments of ``name`` for ``env_id`` and ``robot`` ({} when none are recorded), updated by
    those of ``tier`` where the entry has them (``tiers: {robust: {kwargs: ...}}``; other tiers use the plain ones)."""
    import yaml

    path = gains_path(name)
    if env_id is None or robot is None or not path.is_file():
        return {}
    data = yaml.safe_load(path.read_text()) or {}
    entry = (data.get(env_id) or {}).get(robot) if isinstance(data, dict) else None
    if entry is None:
        return {}
    kw = entry.get("kwargs") if isinstance(entry, dict) else None
    if not isinstance(kw, dict):
        raise ValueError(f"gains file {path}: {env_id} / {robot} needs a mapping 'kwargs'")
    tiers = entry.get("tiers") or {}
    if not isinstance(tiers, dict):
        raise ValueError(f"gains file {path}: {env_id} / {robot}: 'tiers' must map a tier to {{kwargs: ...}}")
    if tier is not None and tier in tiers:
        tkw = tiers[tier].get("kwargs") if isinstance(tiers[tier], dict) else None
        if not isinstance(tkw, dict):
            raise ValueError(f"gains file {path}: {env_id} / {robot} / tiers / {tier} needs a mapping 'kwargs'")
        return {**kw, **tkw}
    return dict(kw)


def make(name: str, env: gym.Env, *, tier: str | None = None, **kwargs: Any) -> BasePolicy:
    """Build the reference policy ``name`` for ``env``, with the tuned gains of the env's id, robot and ``tier``
    (:func:`tuned_gains`; ``tier`` None: the plain ones) under the explicit ``kwargs``."""
    cls = policy_class(name)
    spec = getattr(env, "spec", None)
    defaults = tuned_gains(name, getattr(spec, "id", None), getattr(env.unwrapped, "robot", None), tier)
    return cls(env, **{**defaults, **kwargs})


__all__ = ["BasePolicy", "CONFIG_DIR", "POLICIES", "gains_path", "make", "policy_class", "tuned_gains"]
