"""Starting a training run from a trained agent's weights (``vs-gym train --init-from AGENT``; the RL Zoo's
``--trained-agent``): fine-tuning a cloned student with reinforcement learning on its tier (docs/agents.md), and
``--critic-warmup N``: the first ``N`` gradient updates of an off-policy run (SAC, TD3) train the critic only.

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
#: the algorithms with an actor apart from their critic (``--critic-warmup``)
ACTOR_CRITIC = ("sac", "td3")


def check_critic_warmup(algo: str, updates: int) -> int:
    """``updates`` if it is an integer >= 0 that ``algo`` can use (ValueError naming ``--critic-warmup`` else)."""
    if isinstance(updates, bool) or not isinstance(updates, int) or updates < 0:
        raise ValueError(f"--critic-warmup must be a non-negative integer, got {updates!r}")
    if updates and algo not in ACTOR_CRITIC:
        raise ValueError(f"--critic-warmup: {algo} has no separate actor to hold still (one of {list(ACTOR_CRITIC)})")
    return updates


def critic_warmup_callback(updates: int) -> Any:
    """An SB3 callback that holds the actor still (its parameters out of autograd, so its optimiser skips them)
    until the model has made ``updates`` gradient updates: a critic trained for another reward (a warm start)
    catches up before the actor follows its gradient. A resumed run past ``updates`` starts with the actor free."""
    from stable_baselines3.common.callbacks import BaseCallback

    class CriticWarmup(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.frozen = False

        def _set(self, frozen: bool) -> None:
            for p in self.model.actor.parameters():
                p.requires_grad_(not frozen)
            self.frozen = frozen

        def _on_training_start(self) -> None:
            self._set(int(self.model._n_updates) < updates)

        def _on_step(self) -> bool:
            if self.frozen and int(self.model._n_updates) >= updates:
                self._set(False)
            return True

        def _on_training_end(self) -> None:
            if self.frozen:
                self._set(False)  # the saved model's actor is trainable again

    return CriticWarmup()


@dataclass(frozen=True)
class WarmStart:
    """The weights of a trained agent (``state``: name -> tensor), where they came from, and their SHA-256."""

    path: Path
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
        from agents import checkpoint_sidecar
        from agents.learn.zoo import sidecar

        stats = checkpoint_sidecar(path, "vecnormalize") or sidecar(path, "vecnormalize.pkl")
        if stats.is_file():
            raise ValueError(f"--init-from {path}: the model normalises its observations ({stats.name} beside it); "
                             "starting a run from it is not supported")
        try:
            model = algo_class(algo).load(str(path), device="cpu",
                                          custom_objects={"replay_buffer_class": None, "replay_buffer_kwargs": {}})
        except Exception as e:  # noqa: BLE001 - a corrupt or foreign zip: one line naming it
            raise ValueError(f"--init-from {path}: not a {algo} model ({type(e).__name__}: {e})") from None
        state = model.policy.state_dict()
    else:
        raise ValueError(f"--init-from {path}: expected an agent .json or an SB3 .zip")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    return WarmStart(path, digest, {k: v.detach().clone() for k, v in state.items()})


__all__ = ["ACTOR_CRITIC", "KEPT_FROM_CONFIG", "WarmStart", "check_critic_warmup", "critic_warmup_callback",
           "read_init"]
