# The student of behaviour cloning (python -m agents.learn.imitate, docs/agents.md "Imitation"): ppo-precise.yaml's
# entries (the same action map, ErrorScaledAction ref_px 5, floor 0.005, and extractor) with a wider network,
# [256, 256], for the reference planners' path-following behaviour; imitation uses the policy and the action map
# only (no RL setting applies). The reward wrapper stays so the agent can be fine-tuned with vs-gym train.
#   python -m agents.learn.imitate --teacher visibility-planner --env vs_gym/PointsFace-v2 --tier occluded \
#       --env-kwargs obstacle_obs=true --config agents/configs/ppo-imitate.yaml --out runs/pf-occ-bc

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
  policy_kwargs: "dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-1.0, features_extractor_kwargs=dict(env_id='vs_gym/PointsFace-v2'))"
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
  policy_kwargs: "dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-1.0, features_extractor_kwargs=dict(env_id='vs_gym/CirclePoint-v2'))"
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
  policy_kwargs: "dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-1.0, features_extractor_kwargs=dict(env_id='vs_gym/ThreeSpheres-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 0.1, log_cap_px: 300.0,
                                  bonus: 0.0, penalty: 100.0, pose_weight: 2.0, precise_bonus: 100.0,
                                  imprecise_bonus: -50.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 5.0, floor: 0.005}
