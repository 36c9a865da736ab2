# SAC on PointsFace with the free-flying camera, three seeds (the shipped hyperparameters of
# agents/configs/sac.yaml, 20k steps each): vs-gym sweep --config sac-pointsface-free --backend ray --workers 3
description: SAC on PointsFace (robot free), 3 seeds x 20k steps
algo: sac
env: vs_gym/PointsFace-v2
robot: free
seed: [0, 1, 2]
n_timesteps: 20000
eval_freq: 5000
eval_episodes: 10
save_freq: 5000
