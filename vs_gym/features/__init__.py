"""Visual features: the math of the targets' feature sets (:attr:`vs_gym.targets.Target.features`), each with
``project(cTo)``, ``interaction(cTo)`` (single poses or ``(..., 4, 4)`` batches, :mod:`vs_gym.features.batch`) and
key points."""

from vs_gym.features.base import FeatureSet, make_feature_set
from vs_gym.features.circle import CircleFeature
from vs_gym.features.pointset import PointsFeature
from vs_gym.features.spheres import SpheresFeature

__all__ = ["FeatureSet", "PointsFeature", "CircleFeature", "SpheresFeature", "make_feature_set"]
