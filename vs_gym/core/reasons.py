"""Termination reasons: the one spelling, and the integer codes the kernels use (``0`` = none)."""

from __future__ import annotations

import numpy as np

#: ``info["termination_reason"]`` values other than None, in code order (code = index + 1)
TERMINATION_REASONS: tuple[str, ...] = ("success", "fov", "self_occlusion", "occlusion", "collision")
#: code -> reason (``REASONS[0]`` is None: the episode goes on)
REASONS: tuple[str | None, ...] = (None, *TERMINATION_REASONS)
#: reason -> code
CODE: dict[str | None, int] = {r: i for i, r in enumerate(REASONS)}
NONE, SUCCESS, FOV, SELF_OCCLUSION, OCCLUSION, COLLISION = range(6)
#: code -> reason as an object array (vectorised lookup)
REASON_OBJECTS = np.array(REASONS, dtype=object)
#: reasons of a failure (every termination but success)
FAILURES: tuple[str, ...] = TERMINATION_REASONS[1:]
