algo: ppo
env_id: vs_gym/CirclePoint-v2
tier: occluded
split:
  tier: occluded
  suite: circlepoint-free-occluded
  starts: pool
  train_starts: configs/splits/starts/circlepoint-free-occluded-train.json
  validation_starts: configs/splits/starts/circlepoint-free-occluded-validation.json
  env_kwargs:
    robot: free
    scenario: circlepoint-occluded
env_kwargs:
  robot: free
  scenario: circlepoint-occluded
  obstacle_obs: true
seed: 0
imitation:
  algo: ppo
  env_id: vs_gym/CirclePoint-v2
  tier: occluded
  teacher: visibility-planner
  env_kwargs:
    obstacle_obs: true
  config: configs/agents/ppo-precise.yaml
  episodes: 200
  epochs: 30
  batch_size: 256
  lr: 0.001
  validation_episodes: 25
  seed: 0
  noise:
  - 0.0
  - 0.05
  - 0.1
  - 0.15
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
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0,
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
