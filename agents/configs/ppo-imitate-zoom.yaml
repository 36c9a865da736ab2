# ppo-imitate.yaml's CirclePoint student with a finer log zoom of the feature error: the extractor's first input is
# sign(e) log(1 + |e| / zoom_px) (agents/learn/policies.py), zoom_px 0.05 instead of 2 px, so errors of a tenth of a
# pixel still move the input (at 2 px the first input is nearly linear and small below 1 px), for a student that has
# to settle inside the goal set as IBVS does (docs/agents.md, "Imitation"). The shipped CirclePoint ppo.json:
#   python -m agents.learn.imitate --teacher ibvs --env vs_gym/CirclePoint-v2 --tier easy --dagger 0.5 \
#       --noise 0 0.02 0.02 0.02 0.02 0.02 --episodes 300 --config agents/configs/ppo-imitate-zoom.yaml \
#       --out runs/cp-easy-ibvsdz-s0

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
  policy_kwargs: "dict(net_arch=[256, 256], activation_fn=nn.Tanh, log_std_init=-1.0, features_extractor_kwargs=dict(env_id='vs_gym/CirclePoint-v2', zoom_px=0.05))"
  env_wrapper:
    - agents.learn.train.ShapedReward: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 0.1, log_cap_px: 300.0,
                                  bonus: 0.0, penalty: 100.0, pose_weight: 2.0, precise_bonus: 100.0,
                                  imprecise_bonus: -50.0}
    - agents.learn.wrappers.ErrorScaledAction: {ref_px: 5.0, floor: 0.005}
