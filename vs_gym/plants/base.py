"""The interface every plant implements (used by :class:`vs_gym.env.VisualServoEnv`)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class Plant(ABC):
    """Moves the camera; exposes the relative pose ``cTo`` (target in camera frame)."""

    #: number of joint-velocity inputs for ``control="joints"`` (0 if unsupported)
    n_joints: int = 0

    @property
    @abstractmethod
    def cTo(self) -> Array:
        """Current target pose in the camera frame (4x4)."""

    @abstractmethod
    def reset(self, cTo: Array) -> None:
        """Place the camera so that the target is at ``cTo``; ``ValueError`` if that is impossible."""

    @abstractmethod
    def apply_twist(self, xi: Array, dt: float) -> None:
        """Move with the camera twist ``xi = (v, w)`` (camera frame) for ``dt`` seconds."""

    def apply_joint_velocities(self, qdot: Array, dt: float) -> None:
        """Move the joints with velocities ``qdot`` for ``dt`` seconds (arms only)."""
        raise NotImplementedError(f"{type(self).__name__} has no joints")

    def joint_positions(self) -> Array:
        """Joint positions (arms only); empty for the free camera."""
        return np.zeros(0)

    def joint_observation(self) -> Array:
        """Joint positions scaled to [-1, 1] by the joint limits (arms only)."""
        return np.zeros(0)

    def in_collision(self) -> bool:
        """True if the arm or camera touches the target or the table."""
        return False

    @abstractmethod
    def get_state(self) -> dict[str, Any]:
        """A picklable snapshot of the plant's state."""

    @abstractmethod
    def set_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`get_state`."""

    def close(self) -> None:  # noqa: B027 - optional hook, nothing to release by default
        """Release simulator resources."""
