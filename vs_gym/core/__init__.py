"""The task core: the constrained visual-servoing task written once, as compiled functions of arrays.

Every quantity of a step that does not depend on the plant comes from here, for the single env (``N = 1``) and the
native batch alike (docs/architecture.md, 'The task core'):

* :mod:`vs_gym.core.reasons` — termination reasons and their integer codes (the one spelling);
* :mod:`vs_gym.core.jit` — how kernels are compiled (numba, cached on disk; the one place that imports numba);
* :mod:`vs_gym.core.se3` — the free camera's exact pose update (SPEC I.8) and the pose error to the goal;
* :mod:`vs_gym.core.view` — the checks shared by every target kind: image margin, facing, occlusion by
  obstacles (segment tests), camera-ball collision, seed 000's admissible set, the observation's rounding;
* :mod:`vs_gym.core.points`, :mod:`vs_gym.core.circle`, :mod:`vs_gym.core.spheres` — each target kind's
  projection, key points and self-occlusion tests, and its view kernel;
* :mod:`vs_gym.core.outcome` — error to the goal, the success hold, reward, termination, pose error;
* :mod:`vs_gym.core.task` — :class:`~vs_gym.core.task.TaskCore`, which holds a task's constants and calls them.

Kernels take arrays and write preallocated outputs row by row, so each row is independent: results do not depend
on the thread count, and a GPU backend can map rows to threads with the same row functions.
"""
