# SAC hyperparameters, RL-Zoo style: 'default' updated by the env id's entry. Keys handled by agents/train.py:
# n_timesteps, policy, normalize (VecNormalize; bool or kwargs; keep false with the error extractor), her (HerReplayBuffer; bool or kwargs), n_envs,
# eval_freq, eval_episodes, checkpoint_freq, env_kwargs, reward_shaping (training-only reward, see ShapedReward).
# Everything else goes to stable_baselines3.SAC(...).
#
# HER relabels goals with achieved feature vectors, so the rare <2 px arrivals are seen for many goals
# (VecNormalize is off with HER: the env's desired goal is constant, so its running variance is zero).
default:
  policy: MultiInputPolicy
  n_timesteps: 150000
  normalize: false
  her: {n_sampled_goal: 4, goal_selection_strategy: future}
  gamma: 0.98
  learning_rate: 0.001
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: {net_arch: [128, 128], features_extractor: error}
  reward_shaping: {scale_px: 100.0, cap: 2.0, log_weight: 1.0, log_px: 2.0, log_cap_px: 300.0, bonus: 10.0,
                   penalty: 100.0}
  eval_freq: 10000
  eval_episodes: 20
  checkpoint_freq: 10000
vs_gym/PointsFace-v1: {}
vs_gym/CirclePoint-v1: {}
vs_gym/ThreeSpheres-v1: {}
