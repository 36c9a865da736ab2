algo: td3
env_id: vs_gym/PointsFace-v1
env_kwargs:
  robot: free
seed: 1
run:
  eval_freq: 10000
  eval_episodes: 20
  save_freq: 20000
  vec: auto
hyperparams:
  policy: agents.learn.policies.TD3ErrorPolicy
  n_timesteps: 100000
  n_envs: 8
  normalize: false
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: dict(n_sampled_goal=4, goal_selection_strategy='future')
  gamma: 0.98
  learning_rate: lin_0.0005
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
  policy_delay: 2
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: dict(net_arch=[64, 64], features_extractor_kwargs=dict(env_id='vs_gym/PointsFace-v1'))
  env_wrapper:
  - agents.learn.train.ShapedReward:
      scale_px: 100.0
      cap: 2.0
      log_weight: 1.0
      log_px: 2.0
      log_cap_px: 300.0
      bonus: 10.0
      penalty: 100.0
  - agents.learn.wrappers.ErrorScaledAction:
      ref_px: 50.0
      floor: 0.05
versions:
  vs_gym: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  python: 3.11.7
