"""Plants: what moves the camera. ``free`` (pure numpy SE(3) integration) and ``panda`` (PyBullet arm)."""

from vs_gym.plants.base import Plant
from vs_gym.plants.free import FreeCameraPlant

__all__ = ["Plant", "FreeCameraPlant"]
