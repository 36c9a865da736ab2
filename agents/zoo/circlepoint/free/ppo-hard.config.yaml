algo: ppo
env_id: vs_gym/CirclePoint-v2
tier: hard
split:
  tier: hard
  suite: circlepoint-free-hard
  starts: pool
  train_starts: agents/splits/starts/circlepoint-free-hard-train.json
  validation_starts: agents/splits/starts/circlepoint-free-hard-validation.json
  env_kwargs:
    robot: free
    scenario: circlepoint-hard
env_kwargs:
  robot: free
  scenario: circlepoint-hard
seed: 2
run:
  eval_freq: 100000
  eval_episodes: 50
  save_freq: 200000
  vec: auto
hyperparams:
  policy: agents.learn.policies.PPOErrorPolicy
  n_timesteps: 3000000
  n_envs: 64
  normalize: false
  n_steps: 64
  batch_size: 512
  n_epochs: 5
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 5.0e-05
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-2.5,
    features_extractor_kwargs=dict(env_id='vs_gym/CirclePoint-v2', zoom_px=0.05))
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
versions:
  vs_gym: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  python: 3.11.7
init_from:
  path: agents/zoo/circlepoint/free/ppo.json
  sha256: 06677f92b4fc0a8db6825ef4fb9a2c5bf12b471e679afe654870faf9c5280648
