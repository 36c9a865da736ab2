# SAC for success v2 and precision (issue #20): agents/configs/sac.yaml's entries (HER on the native batch of 8) with a
# training reward and an action map that ask for a settled stop close to the goal pose:
# - ShapedReward: the log px term with log_px 0.1 (steep far below 2 px: 0.1 px of PointsFace is ~2 mm of pose) and
#   no bonus inside 2 px (a positive reward there pays for never settling; with every reward negative, the success
#   termination is what ends the cost). No pose terms: HER relabels goals, and a pose error read from info is the
#   true goal's, not the relabelled one's (a reward the critic could not tell from its inputs).
# - ErrorScaledAction ref_px 5, floor 0.005: the gain falls towards zero at the goal, so the camera can settle.
#   vs-gym train --algo sac --env vs_gym/PointsFace-v2 --env-kwargs robot=free --config agents/configs/sac-precise.yaml

vs_gym/PointsFace-v2:
  policy: agents.learn.policies.SACErrorPolicy
  n_timesteps: 200000
  n_envs: 8
  normalize: false
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(n_sampled_goal=4, goal_selection_strategy='future')"
  gamma: 0.98
  learning_rate: lin_0.0005
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[64, 64], features_extractor_kwargs=dict(env_id='vs_gym/PointsFace-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 0.1, log_cap_px: 300.0,
                                  bonus: 0.0, penalty: 100.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 5.0, floor: 0.005}

vs_gym/CirclePoint-v2:
  policy: agents.learn.policies.SACErrorPolicy
  n_timesteps: 200000
  n_envs: 8
  normalize: false
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(n_sampled_goal=4, goal_selection_strategy='future')"
  gamma: 0.98
  learning_rate: lin_0.0005
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[64, 64], features_extractor_kwargs=dict(env_id='vs_gym/CirclePoint-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 0.1, log_cap_px: 300.0,
                                  bonus: 0.0, penalty: 100.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 5.0, floor: 0.005}

vs_gym/ThreeSpheres-v2:
  policy: agents.learn.policies.SACErrorPolicy
  n_timesteps: 200000
  n_envs: 8
  normalize: false
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(n_sampled_goal=4, goal_selection_strategy='future')"
  gamma: 0.98
  learning_rate: lin_0.0005
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[64, 64], features_extractor_kwargs=dict(env_id='vs_gym/ThreeSpheres-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 0.1, log_cap_px: 300.0,
                                  bonus: 0.0, penalty: 100.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 5.0, floor: 0.005}
