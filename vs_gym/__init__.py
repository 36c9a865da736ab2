"""vs-gym: constrained visual servoing as a Gymnasium environment. Conventions: :mod:`vs_gym.conventions`.

``import vs_gym`` registers the ids in :data:`ENV_IDS`, each with the native batch
(:class:`vs_gym.vector_env.VisualServoVectorEnv`, ``gym.make_vec(..., vectorization_mode="vector_entry_point")``).
"""

from __future__ import annotations

import gymnasium as gym

from vs_gym.env import VisualServoEnv
from vs_gym.scenarios import load_scenario

__version__ = "0.1.0"

#: id -> default scenario (``configs/scenarios/<name>.yaml``)
ENV_SCENARIOS = {
    "vs_gym/PointsFace-v1": "pointsface",
    "vs_gym/CirclePoint-v1": "circlepoint",
    "vs_gym/ThreeSpheres-v1": "threespheres",
}
ENV_IDS = tuple(ENV_SCENARIOS)

for _env_id, _scenario in ENV_SCENARIOS.items():
    if _env_id not in gym.registry:
        gym.register(
            id=_env_id,
            entry_point="vs_gym.env:VisualServoEnv",
            vector_entry_point="vs_gym.vector_env:VisualServoVectorEnv",  # the native batch (robot="free")
            kwargs={"scenario": _scenario},
            max_episode_steps=load_scenario(_scenario).max_episode_steps,
        )

__all__ = ["ENV_IDS", "ENV_SCENARIOS", "VisualServoEnv", "load_scenario", "__version__"]
