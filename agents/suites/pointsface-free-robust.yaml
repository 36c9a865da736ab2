# Robust tier: the pointsface-free-easy starts (same seeds) under the sim-to-real gaps of vs_gym.wrappers, each drawn per
# episode from the episode's seed: calibration error (fx, fy, cx, cy each off by up to 3 %, the controller's model
# camera), one step of action latency, 0.5 px feature noise and 2 % detection dropout (a lost block keeps its last
# value). The success test is the env's own (true pose and true features).
name: pointsface-free-robust
description: PointsFace, free camera, the easy starts under 3 % calibration error, 1 step of latency, 0.5 px noise and 2 % dropout.
env_id: vs_gym/PointsFace-v2
env_kwargs: {robot: free}
tier: robust
seed: 1000
episodes: 50
env_wrapper:
  - vs_gym.wrappers.CalibrationError: {rel_error: 0.03}
  - vs_gym.wrappers.ActionLatency: {steps: 1}
  - vs_gym.wrappers.FeatureNoise: {sigma_px: 0.5}
  - vs_gym.wrappers.DetectionDropout: {p: 0.02}
