# Occluded threespheres tier: thin posts (and a bar) between the camera and the target, just outside the goal view's lines
# of sight, so that straight-ish camera paths sweep the target's image behind them. No analytic baseline avoids
# them (the tier where a learned agent can beat the classics). Obstacles are in the target frame; they are in the
# simulation scene (the arm and the free camera's 2 cm ball collide with them), the render scene and the visibility test.
name: threespheres-occluded
base: threespheres
description: threespheres with obstacles between camera and target (plain IBVS loses the target in 30-45 % of starts).
initial:
  translation: [[-0.06, 0.06], [-0.06, 0.06], [-0.05, 0.10]]
  rpy: [[-0.15, 0.15], [-0.15, 0.15], [-0.6, 0.6]]
  min_margin_px: 10.0
obstacles:
  - {shape: box, position: [-0.0395, 0.0, -0.2], size: [0.006, 0.30, 0.006], rgba: [0.4, 0.4, 0.4, 1.0]}
  - {shape: box, position: [0.0015, 0.0, -0.2], size: [0.006, 0.30, 0.006], rgba: [0.4, 0.4, 0.4, 1.0]}
