"""vs-gym: constrained visual servoing as a Gymnasium environment. Conventions: :mod:`vs_gym.conventions`.

``import vs_gym`` registers the ids in :data:`ENV_IDS`, each with the native batch
(:class:`vs_gym.vector_env.VisualServoVectorEnv`, ``gym.make_vec(..., vectorization_mode="vector_entry_point")``).
"""

from __future__ import annotations

import gymnasium as gym

from vs_gym.env import VisualServoEnv
from vs_gym.scenarios import load_scenario

__version__ = "0.1.0"

#: id -> default scenario (``vs_gym/scenarios/<name>.yaml``)
ENV_SCENARIOS = {
    "vs_gym/PointsFace-v2": "pointsface",
    "vs_gym/CirclePoint-v2": "circlepoint",
    "vs_gym/ThreeSpheres-v2": "threespheres",
}
ENV_IDS = tuple(ENV_SCENARIOS)
#: the task version of :data:`ENV_IDS` (docs/conventions.md, 'Success test'); earlier versions are not registered
TASK_VERSION = 2


def successor_id(env_id: str) -> str:
    """The registered id that replaces ``env_id``: ``vs_gym/PointsFace-v1`` (or ``-v0``) -> ``vs_gym/PointsFace-v2``;
    a registered id is its own successor. Raises ValueError for an id of no registered env (named)."""
    if env_id in ENV_SCENARIOS:
        return env_id
    name, sep, version = str(env_id).rpartition("-v")
    if sep and version.isdigit() and int(version) < TASK_VERSION:
        new = f"{name}-v{TASK_VERSION}"
        if new in ENV_SCENARIOS:
            return new
    raise ValueError(f"{env_id!r} is not a vs-gym id (registered: {', '.join(ENV_IDS)})")


for _env_id, _scenario in ENV_SCENARIOS.items():
    if _env_id not in gym.registry:
        gym.register(
            id=_env_id,
            entry_point="vs_gym.env:VisualServoEnv",
            vector_entry_point="vs_gym.vector_env:VisualServoVectorEnv",  # the native batch (robot="free")
            kwargs={"scenario": _scenario},
            max_episode_steps=load_scenario(_scenario).max_episode_steps,
        )

__all__ = ["ENV_IDS", "ENV_SCENARIOS", "TASK_VERSION", "VisualServoEnv", "load_scenario", "successor_id",
           "__version__"]
