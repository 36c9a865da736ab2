# Occluded pointsface tier: thin posts (and a bar) between the camera and the target, just outside the goal view's lines
# of sight, so that straight-ish camera paths sweep the target's image behind them. No analytic baseline avoids
# them (the tier where a learned agent can beat the classics). Obstacles are in the target frame; they are in the
# simulation scene (the arm and the free camera's 2 cm ball collide with them), the render scene and the visibility test.
name: pointsface-occluded
base: pointsface
description: pointsface with obstacles between camera and target (plain IBVS loses the target in 30-45 % of starts).
initial:
  translation: [[-0.12, 0.12], [-0.12, 0.12], [-0.10, 0.15]]
  rpy: [[-0.3, 0.3], [-0.3, 0.3], [-0.8, 0.8]]
  min_margin_px: 10.0
  admissible: true
obstacles:
  - {shape: box, position: [0.045, 0.0, -0.12], size: [0.012, 0.40, 0.012], rgba: [0.4, 0.4, 0.4, 1.0]}
  - {shape: box, position: [-0.045, 0.0, -0.12], size: [0.012, 0.40, 0.012], rgba: [0.4, 0.4, 0.4, 1.0]}
  - {shape: box, position: [0.0, 0.07, -0.18], size: [0.40, 0.012, 0.012], rgba: [0.4, 0.4, 0.4, 1.0]}
