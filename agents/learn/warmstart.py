"""Starting a training run from a trained agent's weights (``vs-gym train --init-from AGENT``; the RL Zoo's
``--trained-agent``): fine-tuning a cloned student with reinforcement learning on its tier (docs/agents.md).

The new run's model is built from its own config; the agent's weights are copied into it, every one, with a
checked match of names and shapes. The one exception is PPO's state-independent exploration ``log_std``: it keeps
the config's ``log_std_init``, because how widely a fine-tuning run explores is that run's choice (a cloned student
was fitted deterministically, its ``log_std`` is whatever its config started it at).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: weights the new run's config sets rather than the agent (PPO's exploration standard deviation, in log)
KEPT_FROM_CONFIG = ("log_std",)


@dataclass(frozen=True)
class WarmStart:
    """The weights of a trained agent (``state``: name -> tensor), where they came from, and their SHA-256."""

    path: Path
    algo: str
    sha256: str
    state: dict[str, Any]

    def apply(self, policy: Any) -> None:
        """Copy the weights into ``policy`` (an SB3 policy of the same network); ValueError naming the file and the
        first mismatching weight otherwise, before anything is copied."""
        own = policy.state_dict()
        missing = sorted(set(own) - set(self.state))
        extra = sorted(set(self.state) - set(own))
        if missing or extra:
            raise ValueError(f"--init-from {self.path}: its network does not match the config's (weights only in "
                             f"the config's network: {missing[:3]}; only in the agent's: {extra[:3]})")
        for name, value in self.state.items():
            if tuple(value.shape) != tuple(own[name].shape):
                raise ValueError(f"--init-from {self.path}: weight {name!r} has shape {tuple(value.shape)}, the "
                                 f"config's network {tuple(own[name].shape)}")
        copied = {k: (own[k] if k in KEPT_FROM_CONFIG else v) for k, v in self.state.items()}
        policy.load_state_dict(copied, strict=True)


def read_init(path: str | Path, algo: str) -> WarmStart:
    """The weights of ``path``: a vs-gym agent ``.json`` (safetensors beside it, never unpickled) or an SB3
    ``.zip`` (unpickled: trusted files only; the CLI warns). ValueError naming the file when it is missing, of
    another algorithm, or not a model."""
    from agents import algo_class

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"--init-from {path}: no such file")
    if path.suffix == ".json":
        from agents.learn.safemodel import load_policy

        policy, obs_rms, desc = load_policy(path)
        if desc.get("algo") != algo:
            raise ValueError(f"--init-from {path}: a {desc.get('algo')} agent, not {algo}")
        if obs_rms is not None:
            raise ValueError(f"--init-from {path}: the agent normalises its observations (VecNormalize statistics); "
                             "starting a run from it is not supported")
        state = policy.state_dict()
    elif path.suffix == ".zip":
        if path.with_suffix(".vecnormalize.pkl").is_file():
            raise ValueError(f"--init-from {path}: the model normalises its observations ("
                             f"{path.with_suffix('.vecnormalize.pkl').name}); starting a run from it is not supported")
        try:
            model = algo_class(algo).load(str(path), device="cpu",
                                          custom_objects={"replay_buffer_class": None, "replay_buffer_kwargs": {}})
        except Exception as e:  # noqa: BLE001 - a corrupt or foreign zip: one line naming it
            raise ValueError(f"--init-from {path}: not a {algo} model ({type(e).__name__}: {e})") from None
        state = model.policy.state_dict()
    else:
        raise ValueError(f"--init-from {path}: expected an agent .json or an SB3 .zip")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    return WarmStart(path, algo, digest, {k: v.detach().clone() for k, v in state.items()})


__all__ = ["KEPT_FROM_CONFIG", "WarmStart", "read_init"]
