# Occluded circlepoint tier: thin posts (and a bar) between the camera and the target, just outside the goal view's lines
# of sight, so that straight-ish camera paths sweep the target's image behind them. No analytic baseline avoids
# them (the tier where a learned agent can beat the classics). Obstacles are in the target frame; they are in the
# simulation scene (the arm and the free camera's 2 cm ball collide with them), the render scene and the visibility test.
name: circlepoint-occluded
base: circlepoint
description: circlepoint with obstacles between camera and target (plain IBVS loses the target in 30-45 % of starts).
initial:
  translation: [[-0.08, 0.08], [-0.08, 0.08], [-0.05, 0.12]]
  rpy: [[-0.3, 0.3], [-0.3, 0.3], [-0.8, 0.8]]
  min_margin_px: 10.0
obstacles:
  - {shape: box, position: [0.046, 0.0, -0.07], size: [0.008, 0.30, 0.008], rgba: [0.4, 0.4, 0.4, 1.0]}
  - {shape: box, position: [-0.046, 0.0, -0.07], size: [0.008, 0.30, 0.008], rgba: [0.4, 0.4, 0.4, 1.0]}
