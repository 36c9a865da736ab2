# PPO hyperparameters, RL-Zoo style: 'default' updated by the env id's entry (keys: see sac.yaml).
# Everything not handled by agents/train.py goes to stable_baselines3.PPO(...).
default:
  policy: MultiInputPolicy
  n_timesteps: 1000000
  normalize: false   # ErrorFeatures reads raw features (see sac.yaml)
  n_envs: 1
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {net_arch: [128, 128], activation_fn: tanh, log_std_init: -1.0, features_extractor: error}
  reward_shaping: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 2.0, log_cap_px: 300.0, bonus: 10.0,
                   penalty: 100.0}
  eval_freq: 20000
  eval_episodes: 20
  checkpoint_freq: 50000
vs_gym/PointsFace-v1: {}
vs_gym/CirclePoint-v1: {}
vs_gym/ThreeSpheres-v1: {}
