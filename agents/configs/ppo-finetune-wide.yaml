# PPO fine-tuning of a cloned student with the wide network (docs/agents.md, 'Fine-tuning the cloned students with
# PPO'): agents/configs/ppo-imitate.yaml with the two changes of ppo-finetune.yaml (learning_rate 5e-5,
# log_std_init -2.5; `--init-from` copies every weight but PPO's log_std), for the [256, 256] students:
#   vs-gym train --algo ppo --env vs_gym/CirclePoint-v2 --tier robust --vec dummy \
#       --config agents/configs/ppo-finetune-wide.yaml --init-from agents/students/circlepoint/free/ppo-robust.json
# (one entry per id: the reward and action map are the student's own, so the fine-tuned agent keeps them)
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
  learning_rate: 5.0e-05
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-2.5, features_extractor_kwargs=dict(env_id='vs_gym/PointsFace-v2'))"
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
  learning_rate: 5.0e-05
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-2.5, features_extractor_kwargs=dict(env_id='vs_gym/CirclePoint-v2'))"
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
  learning_rate: 5.0e-05
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-2.5, features_extractor_kwargs=dict(env_id='vs_gym/ThreeSpheres-v2'))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 0.1, log_cap_px: 300.0,
                                  bonus: 0.0, penalty: 100.0, pose_weight: 2.0, precise_bonus: 100.0,
                                  imprecise_bonus: -50.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 5.0, floor: 0.005}
