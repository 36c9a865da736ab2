algo: dagger-pixels
env_id: vs_gym/PointsFace-v1
env_kwargs:
  robot: free
distill:
  env_id: vs_gym/PointsFace-v1
  robot: free
  teacher: ibvs
  image_size:
  - 84
  - 84
  episodes: 120
  beta: 0.5
  epochs: 8
  batch_size: 64
  lr: 0.001
  keypoints: 4
  channels: 8
  kernel: 1
  aux_weight: 1.0
  net_arch:
  - 256
  - 256
  validation_episodes: 20
  seed: 0
  max_steps: 200
  iterations: 8
  floor: 0.01
