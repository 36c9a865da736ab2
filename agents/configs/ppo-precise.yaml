# PPO for success v2 and precision (issue #20): agents/configs/ppo.yaml's PointsFace entry with a training reward and
# action map that ask for a precise, settled stop (the agent's own business; evaluation uses the env's reward):
# - ShapedReward: log px term with log_px 0.1 (steep below 2 px: the 2 px set's edge is still ~20-50 mm from the goal
#   pose); no per-step bonus inside 2 px (a positive reward there pays for never settling: v2 timeouts); pose terms
#   from the simulator's info (training only; the policy still observes features): pose_weight x a log of
#   q = max(pose error / 5 mm, angle / 1 deg), and on the success termination precise_bonus (q <= 1) or
#   imprecise_bonus (q > 1).
# - ErrorScaledAction ref_px 5, floor 0.005: the gain falls to zero at the goal (floor 0.05 moves >= 4.5 mm over a
#   10-step hold at full action: no settle) and stays large enough below 2 px to reach the pose (ref 50 px: gain 0.04 at
#   2 px, the agent settled at the edge, ~50 mm off).
#   vs-gym train --algo ppo --env vs_gym/PointsFace-v2 --env-kwargs robot=free --config agents/configs/ppo-precise.yaml
# (one entry per id, the same settings; CirclePoint and ThreeSpheres as PointsFace)

vs_gym/PointsFace-v2:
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
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0, features_extractor_kwargs=dict(env_id='vs_gym/PointsFace-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 0.1, log_cap_px: 300.0,
                                  bonus: 0.0, penalty: 100.0, pose_weight: 2.0, precise_bonus: 100.0,
                                  imprecise_bonus: -50.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 5.0, floor: 0.005}

vs_gym/CirclePoint-v2:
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
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0, features_extractor_kwargs=dict(env_id='vs_gym/CirclePoint-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 0.1, log_cap_px: 300.0,
                                  bonus: 0.0, penalty: 100.0, pose_weight: 2.0, precise_bonus: 100.0,
                                  imprecise_bonus: -50.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 5.0, floor: 0.005}

vs_gym/ThreeSpheres-v2:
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
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0, features_extractor_kwargs=dict(env_id='vs_gym/ThreeSpheres-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 0.1, log_cap_px: 300.0,
                                  bonus: 0.0, penalty: 100.0, pose_weight: 2.0, precise_bonus: 100.0,
                                  imprecise_bonus: -50.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 5.0, floor: 0.005}
