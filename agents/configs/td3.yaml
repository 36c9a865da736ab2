# TD3 hyperparameters in the RL Baselines3 Zoo's own format: one complete entry per env id (the Zoo reads only
# the env id's entry; 'default' is a fallback for other ids). Read by both
#   python -m rl_zoo3.train --algo td3 --env vs_gym/PointsFace-v2 --gym-packages vs_gym \
#       --conf-file agents/configs/td3.yaml --env-kwargs robot:"'free'"
#   vs-gym train --algo td3 --env vs_gym/PointsFace-v2 --env-kwargs robot=free
# policy: agents.learn.policies.TD3ErrorPolicy = SB3's MultiInputPolicy with the ErrorFeatures extractor (goal error in
#   px, log zoom; its scale is computed from features_extractor_kwargs' env_id). normalize: false with it (it reads
#   raw features; the desired goal is constant, so VecNormalize's variance would be zero).
# env_wrapper: agents.learn.train.ShapedReward, the training-only reward (evaluation uses the env's own reward), and
#   agents.learn.wrappers.ErrorScaledAction, the agent's action map (velocity = action x clip(error / 50 px, 0.05, 1));
#   it is part of the agent: a shipped agent records it and zoo:td3 applies it (docs/agents.md).
# noise_type/noise_std: Gaussian exploration noise on the normalised action (the Zoo's keys).
# Strings (policy_kwargs, replay_buffer_kwargs) are Python expressions, evaluated as the Zoo does.
# Run settings are command-line options, not hyperparameters: --eval-freq, --eval-episodes, --save-freq.

vs_gym/PointsFace-v2:
  policy: agents.learn.policies.TD3ErrorPolicy
  n_timesteps: 100000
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
  policy_delay: 2
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64], features_extractor_kwargs=dict(env_id='vs_gym/PointsFace-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 2.0, log_cap_px: 300.0,
                                  bonus: 10.0, penalty: 100.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 50.0, floor: 0.05}

vs_gym/CirclePoint-v2:
  policy: agents.learn.policies.TD3ErrorPolicy
  n_timesteps: 100000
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
  policy_delay: 2
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64], features_extractor_kwargs=dict(env_id='vs_gym/CirclePoint-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 2.0, log_cap_px: 300.0,
                                  bonus: 10.0, penalty: 100.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 50.0, floor: 0.05}

vs_gym/ThreeSpheres-v2:
  policy: agents.learn.policies.TD3ErrorPolicy
  n_timesteps: 100000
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
  policy_delay: 2
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64], features_extractor_kwargs=dict(env_id='vs_gym/ThreeSpheres-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 2.0, log_cap_px: 300.0,
                                  bonus: 10.0, penalty: 100.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 50.0, floor: 0.05}
