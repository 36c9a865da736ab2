"""``vs-gym train`` over the RL Zoo: rl_zoo3's own ExperimentManager turns a Zoo entry into the model's arguments.

:class:`VsGymExperimentManager` subclasses :class:`rl_zoo3.exp_manager.ExperimentManager` and uses its
hyperparameter preprocessing as it is, so ``vs-gym train`` and ``python -m rl_zoo3.train`` read one entry of
``agents/configs/<algo>.yaml`` with the same code and build the same agent from the same seed
(``tests/test_training.py`` compares the two models' weights and constructor arguments):

* covered by the Zoo, used here: schedules (``lin_<x>`` and constants), ``normalize`` (bool, dict or a Python
  string; the algorithm's ``gamma``), the Python-expression strings (``policy_kwargs``, ``replay_buffer_class``,
  ``replay_buffer_kwargs``), the dotted ``policy`` class, a ``train_freq`` list, action noise (``noise_type``,
  ``noise_std``), ``callback`` classes, and the keys that are not constructor arguments (``n_envs``,
  ``n_timesteps``, ``env_kwargs``, ``env_wrapper``, ``vec_env_wrapper``, ``frame_stack``).
* not covered, kept in :mod:`agents.learn.train` (the ExperimentManager of rl_zoo3 2.x, read for this):
  interrupt-safe resume. The Zoo's ``learn`` saves the model on Ctrl-C (it catches KeyboardInterrupt) but not on
  SIGTERM, which is what schedulers send; its ``--save-freq`` checkpoints (SB3's CheckpointCallback, replay buffer
  and VecNormalize sidecars included) are written in place, not atomically; ``--trained-agent`` continues from a
  zip with the ``replay_buffer.pkl`` beside it (the final one, not a checkpoint's sidecar), restarts the step count
  (``learn`` with ``reset_num_timesteps`` left true) in a new log folder and keeps no validation history. Also
  kept: the native batch as the training vector env (the Zoo's ``create_envs`` builds Dummy/SubprocVecEnv of single
  envs); the validation curve on the tier's validation split; the
  :class:`~agents.learn.policies.ErrorFeatures` scale of the env actually trained on
  (:func:`agents.learn.train.build_model_kwargs`).

Preprocessing only: nothing is written (no log folder is created) and no env is built here.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import io
import types
from dataclasses import dataclass, field
from typing import Any

import vs_gym  # noqa: F401  (registers the ids the Zoo's constructor looks up)


@dataclass
class ZooEntry:
    """A Zoo entry preprocessed by the Zoo: the policy, the algorithm's constructor kwargs, VecNormalize kwargs
    (None: no normalisation) and the entry's callbacks."""

    policy: Any
    kwargs: dict[str, Any]
    normalize_kwargs: dict[str, Any] | None
    callbacks: list[Any] = field(default_factory=list)


def _manager_class() -> type:
    from rl_zoo3.exp_manager import ExperimentManager

    class VsGymExperimentManager(ExperimentManager):
        """rl_zoo3's ExperimentManager reduced to its hyperparameter preprocessing (no log folder, no envs)."""

        def __init__(self, algo: str, env_id: str) -> None:
            super().__init__(argparse.Namespace(), algo, env_id, log_folder="", verbose=0)

        def preprocess(self, hp: dict[str, Any], action_env: Any) -> ZooEntry:
            """The Zoo's ``_preprocess_hyperparams`` and ``_preprocess_action_noise`` of a copy of ``hp``
            (``action_env``: anything with the env's ``action_space``); their prints are swallowed."""
            with contextlib.redirect_stdout(io.StringIO()):
                kwargs, _, callbacks, _ = self._preprocess_hyperparams(copy.deepcopy(hp))
                kwargs = self._preprocess_action_noise(kwargs, {}, action_env)
            policy = kwargs.pop("policy", "MultiInputPolicy")
            norm = dict(self.normalize_kwargs) if self.normalize else None
            return ZooEntry(policy, kwargs, norm, list(callbacks))

    return VsGymExperimentManager


def zoo_preprocess(algo: str, env_id: str, hp: dict[str, Any], action_env: Any) -> ZooEntry:
    """The Zoo entry ``hp`` of ``algo`` on ``env_id`` as rl_zoo3's ExperimentManager preprocesses it
    (``action_env``: the env trained on, for its action space; ValueError, one line, naming what the Zoo could not
    read)."""
    manager = _manager_class()(algo, env_id)
    try:
        return manager.preprocess(hp, action_env)
    except Exception as e:  # noqa: BLE001 (the Zoo evaluates the config's Python strings: anything may raise)
        msg = " ".join(str(e).split()) or type(e).__name__
        raise ValueError(f"the RL Zoo cannot read this entry ({type(e).__name__}: {msg})") from None


def zoo_normalize_kwargs(hp: dict[str, Any]) -> dict[str, Any] | None:
    """VecNormalize kwargs of the entry's ``normalize`` by the Zoo's rule (true, a dict or a string; the
    algorithm's gamma), or None: the Zoo's ``_preprocess_normalization`` on the two keys it reads (it depends on no
    algorithm or env, so no manager is built)."""
    from rl_zoo3.exp_manager import ExperimentManager

    state = types.SimpleNamespace(normalize=False, normalize_kwargs={})
    ExperimentManager._preprocess_normalization(state, {k: copy.deepcopy(hp[k]) for k in ("normalize", "gamma")
                                                         if k in hp})
    return dict(state.normalize_kwargs) if state.normalize else None
