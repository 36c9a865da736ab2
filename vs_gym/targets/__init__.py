"""Target kinds: the abstract :class:`Target` and one class per kind (points, circle + marker, spheres).

The scenario loader maps a YAML ``target.kind`` to a class through :data:`vs_gym.scenarios.TARGET_KINDS`; add a
kind with :func:`vs_gym.scenarios.register_target_kind` (README, 'Adding a target kind').
"""

from vs_gym.targets.base import Ball, Disc, FaceBody, Part, Target
from vs_gym.targets.circle import CircleTarget
from vs_gym.targets.points import PointsTarget
from vs_gym.targets.spheres import SpheresTarget

__all__ = ["Target", "PointsTarget", "CircleTarget", "SpheresTarget", "FaceBody", "Disc", "Ball", "Part"]
