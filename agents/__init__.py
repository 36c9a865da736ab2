"""Learned agents for vs-gym: Stable-Baselines3 training, seeded evaluation suites and the comparison harness.

Stable-Baselines3 and torch are imported lazily (inside functions), so ``import agents`` stays light.
"""

from __future__ import annotations

ALGOS = ("ppo", "sac", "td3")

__all__ = ["ALGOS"]
