# TD3 hyperparameters, RL-Zoo style: 'default' updated by the env id's entry (keys: see sac.yaml).
# action_noise: a number is the std of Gaussian exploration noise on the normalised action.
# Everything not handled by agents/train.py goes to stable_baselines3.TD3(...).
default:
  policy: MultiInputPolicy
  n_timesteps: 200000
  normalize: false   # ErrorFeatures reads raw features (see sac.yaml)
  her: {n_sampled_goal: 4, goal_selection_strategy: future}
  gamma: 0.98
  learning_rate: 0.001
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  action_noise: 0.1
  policy_kwargs: {net_arch: [128, 128], features_extractor: error}
  reward_shaping: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 2.0, log_cap_px: 300.0, bonus: 10.0,
                   penalty: 100.0}
  eval_freq: 10000
  eval_episodes: 20
  checkpoint_freq: 20000
vs_gym/PointsFace-v1: {}
vs_gym/CirclePoint-v1: {}
vs_gym/ThreeSpheres-v1: {}
