algo: ppo
env_id: vs_gym/CirclePoint-v2
tier: occluded
split:
  tier: occluded
  suite: circlepoint-free-occluded
  starts: pool
  train_starts: agents/splits/starts/circlepoint-free-occluded-train.json
  validation_starts: agents/splits/starts/circlepoint-free-occluded-validation.json
  env_kwargs:
    robot: free
    scenario: circlepoint-occluded
env_kwargs:
  robot: free
  obstacle_obs: true
  scenario: circlepoint-occluded
seed: 0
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
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.5,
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
versions:
  vs_gym: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  python: 3.11.7
init_from:
  path: agents/zoo/circlepoint/free/ppo-occluded.json
  sha256: cb3d24cf244b9314b5e7fea321fc1491735ba033f783217db5c7994b63d995fb
