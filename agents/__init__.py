"""Learned agents for vs-gym: Stable-Baselines3 training, seeded evaluation suites and the comparison harness.

Stable-Baselines3 and torch are imported lazily (inside functions), so ``import agents`` stays light.
"""

from __future__ import annotations

# Lazy (inside the functions that need them; python3 -X importtime on top of `import agents.cli`): stable_baselines3
# (~2.2 s with torch) and torch (~1.7 s). Every vs-gym command imports this module at start-up.
import re
from pathlib import Path
from typing import Any

ALGOS = ("ppo", "sac", "td3")


def algo_class(algo: str) -> Any:
    """The Stable-Baselines3 class of ``algo`` (imports SB3)."""
    import stable_baselines3 as sb3

    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; one of {list(ALGOS)}")
    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]


def checkpoint_steps(path: str | Path) -> int | None:
    """``N`` of a checkpoint ``ckpt_<N>_steps.zip`` (SB3's CheckpointCallback names), else None."""
    m = re.fullmatch(r"ckpt_(\d+)_steps\.zip", Path(path).name)
    return int(m.group(1)) if m else None


def checkpoint_sidecar(path: str | Path, kind: str) -> Path | None:
    """The ``ckpt_<kind>_<N>_steps.pkl`` saved beside checkpoint ``path`` (``kind``: ``vecnormalize`` or
    ``replay_buffer``), or None when ``path`` is not a checkpoint."""
    n = checkpoint_steps(path)
    return None if n is None else Path(path).with_name(f"ckpt_{kind}_{n}_steps.pkl")


def set_torch_threads(n: int = 1) -> int | None:
    """Pin torch's intra-op threads (``evaluate``/``compare`` call it first, default 1, so per-step compute times
    are comparable across machines and with the single-threaded baselines). Returns the count, or None without
    torch (the analytic baselines do not need it)."""
    if int(n) < 1:
        raise ValueError(f"--threads must be a positive integer, got {n}")
    try:
        import torch
    except ImportError:
        return None
    torch.set_num_threads(int(n))
    return torch.get_num_threads()


__all__ = ["ALGOS", "algo_class", "checkpoint_sidecar", "checkpoint_steps", "set_torch_threads"]
