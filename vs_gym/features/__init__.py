"""Visual features, one class per target kind, each with ``project(cTo)``, ``interaction(cTo)`` and key points."""

from vs_gym.features.base import FeatureSet, make_feature_set
from vs_gym.features.circle import CircleFeature
from vs_gym.features.pointset import PointsFeature
from vs_gym.features.spheres import SpheresFeature

__all__ = ["FeatureSet", "PointsFeature", "CircleFeature", "SpheresFeature", "make_feature_set"]
