# PPO hyperparameters in the RL Baselines3 Zoo's own format: one complete entry per env id (the Zoo reads only
# the env id's entry; 'default' is a fallback for other ids). Read by both
#   python -m rl_zoo3.train --algo ppo --env vs_gym/PointsFace-v2 --gym-packages vs_gym \
#       --conf-file agents/configs/ppo.yaml --env-kwargs robot:"'free'"
#   vs-gym train --algo ppo --env vs_gym/PointsFace-v2 --env-kwargs robot=free
# policy: agents.learn.policies.PPOErrorPolicy = SB3's MultiInputPolicy with the ErrorFeatures extractor (goal error in
#   px, log zoom; its scale is computed from features_extractor_kwargs' env_id). normalize: false with it (it reads
#   raw features; the desired goal is constant, so VecNormalize's variance would be zero).
# env_wrapper: agents.learn.train.ShapedReward, the training-only reward (evaluation uses the env's own reward), and
#   agents.learn.wrappers.ErrorScaledAction, the agent's action map (velocity = action x clip(error / 50 px, 0.05, 1));
#   it is part of the agent: a shipped agent records it and zoo:ppo applies it (docs/agents.md).
# n_envs 64 x n_steps 64 = 4096 samples per update (the native batch under `vs-gym train`).
# Strings (policy_kwargs, replay_buffer_kwargs) are Python expressions, evaluated as the Zoo does.
# Run settings are command-line options, not hyperparameters: --eval-freq, --eval-episodes, --save-freq.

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
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 2.0, log_cap_px: 300.0,
                                  bonus: 10.0, penalty: 100.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 50.0, floor: 0.05}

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
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 2.0, log_cap_px: 300.0,
                                  bonus: 10.0, penalty: 100.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 50.0, floor: 0.05}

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
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 2.0, log_cap_px: 300.0,
                                  bonus: 10.0, penalty: 100.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 50.0, floor: 0.05}
