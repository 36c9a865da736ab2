algo: ppo
env_id: vs_gym/CirclePoint-v2
tier: robust
split:
  tier: robust
  suite: circlepoint-free-robust
  starts: seeded
  train_starts: null
  validation_starts: null
  env_kwargs:
    robot: free
env_kwargs:
  robot: free
seed: 0
imitation:
  algo: ppo
  env_id: vs_gym/CirclePoint-v2
  tier: robust
  teacher: pbvs
  teacher_kwargs:
    oracle_pose: true
    gain: 4
  env_kwargs: {}
  config: agents/configs/ppo-imitate.yaml
  episodes: 300
  epochs: 30
  batch_size: 256
  lr: 0.001
  validation_episodes: 25
  seed: 0
  dagger: 0.5
  noise:
  - 0.0
  - 0.02
  - 0.02
  - 0.02
  - 0.02
  - 0.02
hyperparams:
  policy: agents.learn.policies.PPOErrorPolicy
  n_timesteps: 1000000
  n_envs: 64
  normalize: false
  n_steps: 64
  batch_size: 512
  n_epochs: 5
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-1.0,
    features_extractor_kwargs=dict(env_id='vs_gym/CirclePoint-v2'))
  env_wrapper:
  - agents.learn.train.ShapedReward:
      scale_px: 100.0
      cap: 2.0
      log_weight: 1.0
      log_px: 0.1
      log_cap_px: 300.0
      bonus: 0.0
      penalty: 100.0
      pose_weight: 2.0
      precise_bonus: 100.0
      imprecise_bonus: -50.0
  - agents.learn.wrappers.ErrorScaledAction:
      ref_px: 5.0
      floor: 0.005
