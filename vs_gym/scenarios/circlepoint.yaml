# A circle with one marked point (seed paper 001, section 4.1, scaled by 10 to the arm's workspace).
name: circlepoint
description: Circle of radius 5 cm with a marked point, paper 001 intrinsics (806x602), goal 0.2 m above it.
target:
  kind: circle            # target frame: origin at the circle centre, z = plate normal pointing INTO the plate
  center: [0.0, 0.0, 0.0]
  normal: [0.0, 0.0, 1.0]
  radius: 0.05
  marker: [0.0, -0.05, 0.0]   # AMB-001-4: the point at 270 degrees
body:
  shape: plate
  size: [0.16, 0.16, 0.01]
camera: {fx: 456.0, fy: 448.0, cx: 403.0, cy: 301.0, width: 806, height: 602, near: 0.01, far: 5.0}
goal_pose: {translation: [0.0, 0.0, 0.2], rpy: [0.0, 0.0, 0.0]}
initial:
  translation: [[-0.06, 0.06], [-0.06, 0.06], [-0.05, 0.12]]
  rpy: [[-0.25, 0.25], [-0.25, 0.25], [-0.8, 0.8]]
  min_margin_px: 10.0
dt: 0.05
max_linear_speed: 0.2
max_angular_speed: 1.0
success_threshold_px: 2.0
success_hold_steps: 10        # success = inside the threshold for 10 consecutive steps (0.5 s): crossing the goal never counts
fov_margin_px: 0.0
max_episode_steps: 200
reward_scale_px: 200.0     # dense reward -min(err_px / 200, 1): typical starts are 100-250 px away
failure_penalty: 100.0    # > 1/(1 - gamma) for gamma <= 0.99: leaving the view is always worse than staying
world:
  target_pose: {translation: [0.5, 0.0, 0.01], rpy: [3.141592653589793, 0.0, 0.0]}
  table_height: 0.0
colors:
  circle: [1.0, 0.0, 0.0]
  marker: [0.0, 0.0, 1.0]
