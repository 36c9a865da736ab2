"""Shared fixtures and strategies: random poses for the mathematics tests, env construction helpers."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import settings
from hypothesis import strategies as st

import vs_gym
from vs_gym.geometry import make_pose, rpy_to_matrix

ROBOTS = ("free", "panda")

# CI draws the same examples on every run (a red CI is reproducible, and never a new random draw); local runs keep
# exploring. `.ci/run` sets CI.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


def panda_available() -> bool:
    try:
        import vs_gym.plants.panda  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.fixture(params=vs_gym.ENV_IDS)
def env_id(request: pytest.FixtureRequest) -> str:
    return request.param


@st.composite
def poses(draw: st.DrawFn, depth: tuple[float, float] = (0.2, 0.8), lateral: float = 0.15, tilt: float = 0.7):
    """A random cTo with the target origin in front of the camera."""
    t = np.array(
        [draw(st.floats(-lateral, lateral)), draw(st.floats(-lateral, lateral)), draw(st.floats(*depth))]
    )
    rpy = np.array([draw(st.floats(-tilt, tilt)), draw(st.floats(-tilt, tilt)), draw(st.floats(-np.pi, np.pi))])
    return make_pose(rpy_to_matrix(rpy), t)
