# The test sweep: 2 learning rates x 2 seeds of a tiny SAC, a few hundred steps each (tests/test_sweep.py).
description: tiny SAC grid for the tests (seconds per trial)
algo: sac
env: vs_gym/PointsFace-v2
robot: free
seed: [0, 1]
n_timesteps: 120
hyperparams:
  normalize: false
  learning_starts: 50
  batch_size: 32
  buffer_size: 2000
  policy_kwargs: "dict(net_arch=[16], features_extractor_kwargs=dict(env_id='vs_gym/PointsFace-v2'))"
grid:
  learning_rate: [0.001, 0.0003]
eval_freq: 100
eval_episodes: 1
save_freq: 100
