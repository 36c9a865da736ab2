"""The free-flying camera: the kinematic plant of both seed papers (pure numpy, no PyBullet)."""

from __future__ import annotations

from typing import Any

import numpy as np

from vs_gym.geometry import exp_se3
from vs_gym.plants.base import Array, Plant


class FreeCameraPlant(Plant):
    """``cTo <- exp(-xi^ dt) @ cTo``: the exact pose update for a constant camera twist over ``dt`` (SPEC I.8)."""

    def __init__(self) -> None:
        self._cTo = np.eye(4)

    @property
    def cTo(self) -> Array:
        return self._cTo

    def reset(self, cTo: Array) -> None:
        self._cTo = np.array(cTo, dtype=float)

    def apply_twist(self, xi: Array, dt: float) -> None:
        self._cTo = exp_se3(-np.asarray(xi, dtype=float) * dt) @ self._cTo

    def get_state(self) -> dict[str, Any]:
        return {"cTo": self._cTo.copy()}

    def set_state(self, state: dict[str, Any]) -> None:
        self._cTo = np.array(state["cTo"], dtype=float)
