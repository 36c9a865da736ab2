# PPO fine-tuning of a cloned student (docs/agents.md, 'Fine-tuning the cloned students with PPO'): agents/configs/ppo-imitate-zoom.yaml
# with two changes, for the CirclePoint easy student (`ppo.json`, [256, 256], zoom_px 0.05) on the hard tier:
# - learning_rate 5e-5 (3e-4 there): the value function, which cloning never trained, catches up first;
# - log_std_init -2.5 (-1.0 there): exploration with standard deviation 0.08 in the action space; `--init-from`
#   copies every weight but PPO's log_std, which comes from here.
#   vs-gym train --algo ppo --env vs_gym/CirclePoint-v2 --tier hard \
#       --config agents/configs/ppo-finetune-zoom.yaml --init-from agents/zoo/circlepoint/free/ppo.json
# (one entry per id: the reward and action map are the student's own, so the fine-tuned agent keeps them)
vs_gym/CirclePoint-v2:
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
  policy_kwargs: dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-2.5, features_extractor_kwargs=dict(env_id='vs_gym/CirclePoint-v2', zoom_px=0.05))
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
